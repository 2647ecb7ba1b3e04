#!/usr/bin/env bash
# Create .venv with the pinned dependencies (idempotent) and export the loopback DDS
# environment. Source it (`. scripts/setup.sh`) or let run_sim.sh / run_tests.sh do it.
# Sourced into the user's shell: it never changes the caller's shell options (no `set -e`, which would
# close the terminal at the next failing command); a failed step returns 1 with a message instead.
_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_py="${PYTHON:-python3}"
_flexarm_setup_ok=1
if [ ! -x "$_root/.venv/bin/python" ]; then
  "$_py" -m venv "$_root/.venv" || { echo "scripts/setup.sh: '$_py -m venv $_root/.venv' failed" \
      "(Debian/Ubuntu: apt install python3-venv; or set PYTHON to a Python 3.11 with venv)" >&2; _flexarm_setup_ok=0; }
fi
# which set: FLEXARM_SETUP=runtime (what ./run_sim.sh asks) installs requirements.txt alone; unset (a
# terminal, ./run_tests.sh) requirements-extras.txt too (the gym, sweeps, tests, benches)
_reqs=("$_root/requirements.txt" "$_root/requirements-interfaces.txt")
[ "${FLEXARM_SETUP:-}" = runtime ] || _reqs+=("$_root/requirements-extras.txt")
_stamp="$_root/.venv/.flexarm_requirements"
_want() { cat "${_reqs[@]}" "$_root/constraints.txt"; }
_all() { cat "$_root/requirements.txt" "$_root/requirements-interfaces.txt" "$_root/requirements-extras.txt" \
  "$_root/constraints.txt"; }
# installed already: the set asked for, or everything (runtime is within it)
_installed() { [ -f "$_stamp" ] && { cmp -s "$_stamp" <(_want) || cmp -s "$_stamp" <(_all); }; }
if [ "$_flexarm_setup_ok" = 1 ] && ! _installed; then
  _args=()
  for _r in "${_reqs[@]}"; do _args+=(-r "$_r"); done
  if ! "$_root/.venv/bin/pip" install --disable-pip-version-check -q "${_args[@]}" -c "$_root/constraints.txt"; then
    echo "scripts/setup.sh: installing the pinned requirements into $_root/.venv failed (see above)" >&2
    _flexarm_setup_ok=0
  else
    _want > "$_stamp"
    # compile the step kernel into numba's cache now, so that the first start of the sim takes seconds
    # (the runtime set: the sim node's functions only; the gym's batched ones compile at the full set-up)
    PYTHONPATH="$_root" "$_root/.venv/bin/python" -m flexarm_ros.core.kernel_cache \
      $([ "${FLEXARM_SETUP:-}" = runtime ] && echo --sim) || true
  fi
fi
# control_msgs and simulation_interfaces are not wheels: built once from interfaces/ into a cache shared by
# every checkout on this machine (scripts/build_interfaces.py; nothing is built where a ROS install has them)
_ifaces=""
if [ "$_flexarm_setup_ok" = 1 ] && ! _ifaces="$("$_root/.venv/bin/python" "$_root/scripts/build_interfaces.py")"; then
  echo "scripts/setup.sh: building control_msgs / simulation_interfaces failed (see above); the sim runs" \
       "without its FollowJointTrajectory action and simulation_interfaces services" >&2; _ifaces=""
fi
if [ -n "$_ifaces" ]; then
  case ":${PYTHONPATH:-}:" in *":$_ifaces/lib/python3.11/site-packages:"*) ;; *)
    export PYTHONPATH="$_ifaces/lib/python3.11/site-packages${PYTHONPATH:+:$PYTHONPATH}" ;; esac
  case ":${LD_LIBRARY_PATH:-}:" in *":$_ifaces/lib:"*) ;; *)
    export LD_LIBRARY_PATH="$_ifaces/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;; esac
fi
# DDS stays on loopback (hard rule of these machines). ROS_DOMAIN_ID, unless set: one per checkout,
# the same in every shell (a sim in one terminal and its controller in another find each other;
# two checkouts, e.g. two CI runs, do not cross-talk); the tests and benches pick their own
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export FASTRTPS_DEFAULT_PROFILES_FILE="$_root/config/fastdds_loopback.xml"
export FASTDDS_DEFAULT_PROFILES_FILE="$_root/config/fastdds_loopback.xml"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $(printf %s "$_root" | cksum | cut -d' ' -f1) % 100 + 1 ))}"
export PYTHONPATH="$_root${PYTHONPATH:+:$PYTHONPATH}"
export PATH="$_root/.venv/bin:$PATH"
unset _root _py _stamp _ifaces _reqs _args _r
unset -f _want _all _installed
if [ "$_flexarm_setup_ok" != 1 ]; then
  unset _flexarm_setup_ok
  return 1 2>/dev/null || exit 1  # sourced: back to the caller's shell with status 1; run: exit 1
fi
unset _flexarm_setup_ok
