"""The README's two controller recipes on the thick arm (config/thick_arm.yaml, 1 % modal damping on both
links, dt 1 ms), one place for the benches that run them (controller_runs.py, bench_lockstep.py) and the
test that holds them to the README (test/test_recipes.py).

- ``direct``, the lockstep recipe: the joints driven directly (no hub inertia: with the links free each
  joint turns almost nothing, 8.8e-6 / 3.2e-7 kg m²), so its rate loop is fast and tolerates 20 ms of delay;
- ``geared``, the real-time recipe: geared motors at the joints (a rotor inertia reflected through its
  gear, hub_inertia 0.05 / 0.005 kg m²) and gains 5× softer, which tolerate 133 ms — several times the
  loop delay a busy two-core machine adds in real time.

{name: (sim parameters over thick_arm.yaml, pd_controller parameters, what it is)}
"""
TARGET = [0.6, -0.8]  #: rad, both recipes' pd_controller target
_DAMPED = {"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01}

RECIPES = {
    "direct": (_DAMPED, {"target": TARGET, "kp": [5.0, 0.5], "kd": [0.2, 0.02]},
               "joints driven directly"),
    "geared": ({**_DAMPED, "link1.hub_inertia": 0.05, "link2.hub_inertia": 0.005},
               {"target": TARGET, "kp": [1.0, 0.1], "kd": [0.3, 0.03]},
               "geared motors, hub_inertia 0.05 / 0.005 kg m²"),
}
