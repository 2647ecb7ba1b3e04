"""Every sweep test_sweep.py runs on Ray, on one Ray cluster (a head and two more nodes, 1 CPU each,
ray.cluster_utils.Cluster), run by it once per test run inside a loopback-only network namespace
(harness.netns): Ray binds nowhere else. Prints one JSON document on its last line.

    ray_sweeps.py OUT BASE BROKEN SLOW SEARCH MULTI KILL

in this order, into OUT/<name>:
    base, broken, slow   three sweeps one after another (a case that raises, a case past its timeout)
    resumed              a copy of base's folder whose journal lost its last three rows (a crash), run again
    search               SEARCH's gain search
    multi                MULTI swept over the three nodes
    kill                 KILL swept, the third node removed once three of its cases have finished (last: the
                         cluster has two nodes after it)
"""
import json
import shutil
import sys
import threading
import time
from pathlib import Path

import ray
from ray.cluster_utils import Cluster

from flexarm_ros.sweep.runner import read_journal, run_sweep
from flexarm_ros.sweep.search import search
from flexarm_ros.sweep.spec import load_spec


def main() -> None:
    out, (base, broken, slow, search_spec, multi, kill) = Path(sys.argv[1]), sys.argv[2:8]
    result = {}
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        nodes = [cluster.add_node(num_cpus=1) for _ in range(2)]
        cluster.wait_for_nodes()
        ray.init(address=cluster.address, include_dashboard=False, log_to_driver=False)
        for name, spec in (("base", base), ("broken", broken), ("slow", slow)):
            run_sweep(load_spec(spec), out / name, progress=False, keep_ray=True)
        shutil.copytree(out / "base", out / "resumed")
        journal = out / "resumed" / "journal.jsonl"
        lines = journal.read_text().splitlines()
        journal.write_text("\n".join(lines[:-3]) + "\n")
        (out / "resumed" / "results.csv").unlink()
        run_sweep(load_spec(base), out / "resumed", progress=False, keep_ray=True)
        result["journal_lines"] = [len(lines), len(journal.read_text().splitlines())]
        res = search(load_spec(search_spec), out / "search", progress=False)
        result["search"] = {k: v for k, v in res.items() if k != "trials"}
        result["nodes"] = [n["NodeID"] for n in ray.nodes() if n["Alive"]]
        run_sweep(load_spec(multi), out / "multi", progress=False, keep_ray=True)

        def killer():
            while len(read_journal(out / "kill")) < 3:
                time.sleep(0.05)
            result["removed"] = nodes[-1].node_id
            result["finished_before"] = len(read_journal(out / "kill"))
            cluster.remove_node(nodes[-1], allow_graceful=False)

        threading.Thread(target=killer, daemon=True).start()
        run_sweep(load_spec(kill), out / "kill", progress=False, keep_ray=True)
    finally:
        ray.shutdown()
        cluster.shutdown()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
