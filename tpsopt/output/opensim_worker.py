"""Runs OpenSim on an exported model, in a process of its own (the opensim wheel bundles a CasADi
that clashes with tpsopt's in one process): run as a script, ``python opensim_worker.py``, never
imported (``tpsopt.output.osim.run_opensim`` starts it). Reads a JSON request on stdin, prints a
JSON answer.

Request: {"model": path, "poses_deg": [[MCP, PIP, DIP], ...], "equilibrium": {"theta_deg": [...],
"controls": {"FDP": T_N, ...}} (optional), "settle": {"controls": {...}, "seconds": s} (optional)}.
Answer: lengths (m), moment arms (m, per coordinate) and path point positions in ground (m) of
every actuator's path at each pose; the generalized forces (N m) OpenSim computes at the
equilibrium, in all and from the actuators alone; the joint angles (deg) after a damped forward
simulation from the straight finger; and OpenSim's log while loading the model.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile

sys.path.pop(0)  # run as a script from tpsopt/output: its modules must not shadow others
import opensim as osim  # noqa: E402

COORDINATES = ("MCP_flexion", "PIP_flexion", "DIP_flexion")


def _state(model, theta_deg, controls=None):
    state = model.initSystem()
    for name, angle in zip(COORDINATES, theta_deg, strict=True):
        model.getCoordinateSet().get(name).setValue(state, math.radians(angle), False)
    for i in range(model.getActuators().getSize()):
        actuator = osim.ScalarActuator.safeDownCast(model.getActuators().get(i))
        actuator.overrideActuation(state, True)
        actuator.setOverrideActuation(state, (controls or {}).get(actuator.getName(), 0.0))
    model.realizePosition(state)
    return state


def _in_ground(point, state):
    location = osim.PathPoint.safeDownCast(point).getLocation(state)
    ground = point.getParentFrame().findStationLocationInGround(state, location)
    return ground.get(0), ground.get(1), ground.get(2)


def _generalized_forces(model, state):
    """The generalized force of the applied forces (N m per coordinate) at zero speed: OpenSim's
    inverse dynamics for zero acceleration gives the force still needed, its negative."""
    model.realizeDynamics(state)
    tau = osim.InverseDynamicsSolver(model).solve(state, osim.Vector(state.getNU(), 0.0))
    return [-tau.get(i) for i in range(state.getNU())]


def main():
    request = json.load(sys.stdin)
    answer_fd = os.dup(1)
    os.dup2(2, 1)  # OpenSim logs to standard output; the answer alone goes there
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "opensim.log")
        osim.Logger.addFileSink(log)
        model = osim.Model(request["model"])
        model.initSystem()
        osim.Logger.removeFileSink()
        with open(log) as f:
            answer = {"log": f.read(), "paths": {}}
    actuators = [osim.PathActuator.safeDownCast(model.getActuators().get(i))
                 for i in range(model.getActuators().getSize())]
    for pose in request.get("poses_deg", []):
        state = _state(model, pose)
        for a in actuators:
            path = a.getGeometryPath()
            entry = answer["paths"].setdefault(a.getName(), {"length_m": [], "moment_arm_m": [], "points_m": []})
            entry["length_m"].append(path.getLength(state))
            entry["moment_arm_m"].append([path.computeMomentArm(state, model.getCoordinateSet().get(c))
                                          for c in COORDINATES])
            points = path.getPathPointSet()
            entry["points_m"].append({points.get(k).getName(): list(_in_ground(points.get(k), state))
                                      for k in range(points.getSize())})
    if "equilibrium" in request:
        eq = request["equilibrium"]
        state = _state(model, eq["theta_deg"], eq["controls"])
        answer["generalized_force_Nm"] = _generalized_forces(model, state)
        for i in range(model.getForceSet().getSize()):  # the actuators alone
            force = model.getForceSet().get(i)
            force.set_appliesForce(osim.PathActuator.safeDownCast(force) is not None)
        state = _state(model, eq["theta_deg"], eq["controls"])
        answer["actuator_generalized_force_Nm"] = _generalized_forces(model, state)
        model = osim.Model(request["model"])
    if "settle" in request:
        settle = request["settle"]
        controller = osim.PrescribedController()
        for a in actuators:
            controller.addActuator(model.getActuators().get(a.getName()))
            controller.prescribeControlForActuator(a.getName(), osim.Constant(settle["controls"].get(a.getName(), 0)))
        model.addController(controller)
        state = model.initSystem()
        for name in COORDINATES:
            model.getCoordinateSet().get(name).setValue(state, 0.0, False)
        manager = osim.Manager(model)
        manager.setIntegratorAccuracy(settle.get("accuracy", 1e-8))
        state.setTime(0.0)
        manager.initialize(state)
        state = manager.integrate(settle["seconds"])
        answer["settled_deg"] = [math.degrees(model.getCoordinateSet().get(c).getValue(state)) for c in COORDINATES]
        answer["settled_speed_deg_s"] = [math.degrees(model.getCoordinateSet().get(c).getSpeedValue(state))
                                         for c in COORDINATES]
    os.write(answer_fd, json.dumps(answer).encode())


if __name__ == "__main__":
    main()
