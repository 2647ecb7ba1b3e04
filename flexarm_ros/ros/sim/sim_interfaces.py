"""The standard simulation_interfaces services of the sim (Jazzy, 1.5.1), beside its own ~/pause, ~/step, ~/reset.

    ~/get_simulator_features   GetSimulatorFeatures   what is below, truthfully (no entities, worlds, spawning)
    ~/get_simulation_state     GetSimulationState     playing | paused | stopped
    ~/set_simulation_state     SetSimulationState     play, pause, stop (= pause + reset); quitting is refused
    ~/step_simulation          StepSimulation         n steps while paused
    ~/simulate_steps           SimulateSteps (action) n steps while paused, with progress feedback
    ~/reset_simulation         ResetSimulation        scopes DEFAULT / ALL / TIME|STATE: back to the initial state

States: `stopped` is the state after a stop (paused at the initial state) until something plays or
steps; `paused` covers the fault state too (the result's error_message says so), and a lockstep run
reports `playing` while it waits for its controller. Steps are integration steps (dt each);
stepping publishes what is due at every step, as a running sim does.
"""
from __future__ import annotations

from rclpy.action import ActionServer, CancelResponse
from rclpy.task import Future
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import Result, SimulationState, SimulatorFeatures
from simulation_interfaces.srv import (GetSimulationState, GetSimulatorFeatures, ResetSimulation,
                                       SetSimulationState, StepSimulation)

FEATURES = [SimulatorFeatures.SIMULATION_RESET, SimulatorFeatures.SIMULATION_STATE_GETTING,
            SimulatorFeatures.SIMULATION_STATE_SETTING, SimulatorFeatures.SIMULATION_STATE_PAUSE,
            SimulatorFeatures.STEP_SIMULATION_SINGLE, SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
            SimulatorFeatures.STEP_SIMULATION_ACTION]
#: reset scopes served: everything at once (time and state cannot be reset apart here)
SCOPES = (ResetSimulation.Request.SCOPE_DEFAULT, ResetSimulation.Request.SCOPE_ALL,
          ResetSimulation.Request.SCOPE_TIME | ResetSimulation.Request.SCOPE_STATE)
#: steps of a SimulateSteps goal per executor turn (feedback between chunks; other callbacks run)
CHUNK = 100
#: most steps one StepSimulation call takes (it holds the executor while it steps: ~0.1-0.5 s here);
#: more go through the SimulateSteps action, which steps in chunks and can be canceled
MAX_SERVICE_STEPS = 10_000


def result(code: int, text: str = "") -> Result:
    return Result(result=code, error_message=text)


class SimulationInterfaces:
    """The services and the action, on a SimNode (its lock guards the simulator)."""

    def __init__(self, node):
        self.node = node
        self.stopped = False  #: paused at the initial state by a stop, until played or stepped
        g = node.callback_guards.service
        node.create_service(GetSimulatorFeatures, "~/get_simulator_features", g(self._features))
        node.create_service(GetSimulationState, "~/get_simulation_state", g(self._get_state))
        node.create_service(SetSimulationState, "~/set_simulation_state", g(self._set_state))
        node.create_service(StepSimulation, "~/step_simulation", g(self._step))
        node.create_service(ResetSimulation, "~/reset_simulation", g(self._reset))
        self.action = ActionServer(node, SimulateSteps, "~/simulate_steps", execute_callback=self._simulate,
                                   cancel_callback=lambda _h: CancelResponse.ACCEPT)
        self._ticks: list[Future] = []
        # a turn of the executor between chunks: a timer that runs only while a goal waits for one
        self._timer = node.create_timer(0.002, self._tick)
        self._timer.cancel()

    def _features(self, request, response):
        response.features.features = list(FEATURES)
        response.features.custom_info = (
            "flexarm_ros sim: one flexible planar arm, no entities, spawning or worlds. Reset scopes: "
            "DEFAULT, ALL, TIME|STATE (all at once). Also: FollowJointTrajectory on ~/follow_joint_trajectory, "
            "lockstep co-simulation (parameter lockstep).")
        return response

    def state_now(self) -> tuple[int, str]:
        """(SimulationState value, note) of the simulator now."""
        node = self.node
        with node.lock:
            st = node.sim.status
            state, fault = st.state, st.fault
        if state == "fault":
            return SimulationState.STATE_PAUSED, f"in fault ({fault}); ~/reset_simulation to leave it"
        if state == "paused":
            return (SimulationState.STATE_STOPPED if self.stopped else SimulationState.STATE_PAUSED), ""
        note = f"lockstep: {node.gate.state}" if node.gate is not None else ""
        return SimulationState.STATE_PLAYING, note

    def _get_state(self, request, response):
        response.state.state, note = self.state_now()
        response.result = result(Result.RESULT_OK, note)
        return response

    def _set_state(self, request, response):
        target = request.state.state
        current, note = self.state_now()
        fault = note.startswith("in fault")
        if target == current and not fault:
            response.result = result(SetSimulationState.Response.ALREADY_IN_TARGET_STATE, "already in that state")
        elif target == SimulationState.STATE_PAUSED and current == SimulationState.STATE_STOPPED:
            response.result = result(SetSimulationState.Response.INCORRECT_TRANSITION, "stopped: play or step it first")
        elif target in (SimulationState.STATE_PLAYING, SimulationState.STATE_PAUSED):
            if fault:
                response.result = result(SetSimulationState.Response.STATE_TRANSITION_ERROR, note)
            else:
                self.node.set_paused(target == SimulationState.STATE_PAUSED)
                response.result = result(Result.RESULT_OK)
        elif target == SimulationState.STATE_STOPPED:
            self.node.reset_locked_and_publish(paused=True)
            self.stopped = True
            response.result = result(Result.RESULT_OK)
        else:
            response.result = result(Result.RESULT_FEATURE_UNSUPPORTED,
                                     f"state {target}: this simulator plays, pauses and stops only")
        return response

    def _steps(self, n: int) -> tuple[int, str]:
        """Up to n steps while paused: (steps taken, '' or why it stopped)."""
        node = self.node
        done = 0
        with node.lock:
            if node.sim.status.state != "paused":
                return 0, f"not paused (state: {node.sim.status.state}); pause it first"
            for _ in range(n):
                if not node.sim.single_step():
                    break
                done += 1
                node.stepped_locked(node.gate)
            fault = node.sim.status.fault if node.sim.status.state == "fault" else ""
        node.drain_events()
        self.stopped = False
        return done, (f"fault after {done} steps: {fault}" if fault else "")

    def _step(self, request, response):
        if request.steps > MAX_SERVICE_STEPS:
            response.result = result(Result.RESULT_OPERATION_FAILED,
                                     f"steps: {request.steps} is more than the {MAX_SERVICE_STEPS} one call takes; "
                                     "use the ~/simulate_steps action")
            return response
        done, why = self._steps(int(request.steps))
        response.result = result(Result.RESULT_OK if not why else Result.RESULT_OPERATION_FAILED, why)
        return response

    def _reset(self, request, response):
        if request.scope not in SCOPES:
            response.result = result(Result.RESULT_FEATURE_UNSUPPORTED,
                                     f"scope {request.scope}: only DEFAULT, ALL or TIME|STATE (everything at once)")
            return response
        self.node.reset_locked_and_publish(paused=None)
        self.stopped = False
        response.result = result(Result.RESULT_OK)
        return response

    # ------------------------------------------------------------------ SimulateSteps
    def _tick(self) -> None:
        ticks, self._ticks = self._ticks, []
        self._timer.cancel()
        for f in ticks:
            if not f.done():
                f.set_result(True)

    def _next_turn(self) -> Future:
        f = Future()
        self._ticks.append(f)
        self._timer.reset()
        return f

    async def _simulate(self, handle):
        total = int(handle.request.steps)
        done = 0
        why = ""
        while done < total and not why:
            if handle.is_cancel_requested:
                handle.canceled()
                return SimulateSteps.Result(result=result(Result.RESULT_OPERATION_FAILED,
                                                          f"canceled after {done} of {total} steps"))
            n, why = self._steps(min(CHUNK, total - done))
            done += n
            handle.publish_feedback(SimulateSteps.Feedback(completed_steps=done, remaining_steps=total - done))
            if done < total and not why:
                await self._next_turn()
        if why:
            handle.abort()
            return SimulateSteps.Result(result=result(Result.RESULT_OPERATION_FAILED, why))
        handle.succeed()
        return SimulateSteps.Result(result=result(Result.RESULT_OK))
