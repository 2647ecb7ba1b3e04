"""Sweeps on Ray for test_sweep.py, run by it inside a loopback-only network namespace (harness.netns): Ray
binds nowhere else. Each mode prints one JSON document on its last line.

    ray_sweeps.py local OUT SPEC...       one local cluster (2 CPUs), each spec swept into OUT/<k>
    ray_sweeps.py two_nodes OUT SPEC      a head and a second node (1 CPU each), ray.cluster_utils.Cluster
    ray_sweeps.py kill OUT SPEC           three nodes; the third removed once three cases have finished
    ray_sweeps.py search OUT SPEC         the file's gain search on a local cluster (2 CPUs)
"""
import json
import sys
import threading
import time
from pathlib import Path

import ray

from flexarm_ros.sweep.runner import read_journal, run_sweep
from flexarm_ros.sweep.spec import load_spec


def main() -> None:
    mode, out, specs = sys.argv[1], Path(sys.argv[2]), sys.argv[3:]
    result = {}
    if mode == "search":
        from flexarm_ros.sweep.search import search

        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        try:
            res = search(load_spec(specs[0]), out, progress=False)
        finally:
            ray.shutdown()
        result = {k: v for k, v in res.items() if k != "trials"}
    elif mode == "local":
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        try:
            for k, s in enumerate(specs):
                run_sweep(load_spec(s), out / str(k), progress=False, keep_ray=True)
        finally:
            ray.shutdown()
        result = {"ok": True}
    else:
        from ray.cluster_utils import Cluster

        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
        try:
            nodes = [cluster.add_node(num_cpus=1) for _ in range(1 if mode == "two_nodes" else 2)]
            cluster.wait_for_nodes()
            ray.init(address=cluster.address, include_dashboard=False, log_to_driver=False)
            result["nodes"] = [n["NodeID"] for n in ray.nodes() if n["Alive"]]
            removed = {}
            if mode == "kill":
                def killer():
                    while len(read_journal(out)) < 3:
                        time.sleep(0.05)
                    removed["node"] = nodes[-1].unique_id
                    removed["finished_before"] = len(read_journal(out))
                    cluster.remove_node(nodes[-1], allow_graceful=False)
                threading.Thread(target=killer, daemon=True).start()
            run_sweep(load_spec(specs[0]), out, progress=False, keep_ray=True)
            result.update(removed)
        finally:
            ray.shutdown()
            cluster.shutdown()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
