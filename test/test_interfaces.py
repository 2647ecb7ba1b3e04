"""The interface packages we build (interfaces/) are the official ones to DDS and rosbag2: every type's RIHS01
hash equals the official Jazzy package's (test/data/official_type_hashes.json says how those were made),
in the generated type descriptions and on a running endpoint."""
import json
from pathlib import Path


from conftest import ROOT

OFFICIAL = json.loads((ROOT / "test" / "data" / "official_type_hashes.json").read_text())["hashes"]


def built_hashes() -> dict:
    out = {}
    for pkg in ("control_msgs", "simulation_interfaces"):
        mod = __import__(pkg)
        prefix = Path(mod.__file__).resolve().parents[4]  # <prefix>/lib/python3.x/site-packages/<pkg>/__init__.py
        for f in (prefix / "share" / pkg).glob("*/*.json"):
            for t in json.loads(f.read_text())["type_hashes"]:
                out[t["type_name"]] = t["hash_string"]
    return out


def test_every_built_type_has_the_official_hash():
    built = built_hashes()
    ours = {k: v for k, v in built.items() if k.startswith(("control_msgs/", "simulation_interfaces/"))}
    assert set(ours) == set(OFFICIAL), sorted(set(ours) ^ set(OFFICIAL))
    wrong = {k: (v, OFFICIAL[k]) for k, v in ours.items() if v != OFFICIAL[k]}
    assert not wrong, wrong
    # the one the ROS note gives, written out: FollowJointTrajectory and its goal
    assert OFFICIAL["control_msgs/action/FollowJointTrajectory"] == \
        "RIHS01_738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6"
    assert OFFICIAL["control_msgs/action/FollowJointTrajectory_Goal"] == \
        "RIHS01_8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205"


def test_the_running_sim_offers_the_official_hashes(probe):
    from rosutil import start_sim

    with start_sim(probe, {"real_time_factor": 1.0}):
        topics = {"/flexarm_sim/controller_state": "control_msgs/msg/JointTrajectoryControllerState",
                  "/flexarm_sim/follow_joint_trajectory/_action/feedback":
                      "control_msgs/action/FollowJointTrajectory_FeedbackMessage"}
        seen = {}

        def found():
            for topic, typ in topics.items():
                for info in probe.get_publishers_info_by_topic(topic):
                    seen[typ] = str(info.topic_type_hash)
            return len(seen) == len(topics)
        probe.spin_until(found, 300, "the sim's action and controller-state publishers")
        for typ, h in seen.items():
            assert h == OFFICIAL[typ], (typ, h)
