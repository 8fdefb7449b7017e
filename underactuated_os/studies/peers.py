"""The peers a user would pick instead of ``simulate``, on the same experiment, for the speed benchmark.

Each peer runs the package's own controller (the one law, :meth:`OperationalSpaceController.command`) on the same
URDF, 2 ms zero-order hold, 0.5 ms integration steps, and keeps a minimal log (q, v, tau per period in
preallocated arrays); none of them has ``simulate``'s checks (joint limits, torque limit, energy guard, supervisor,
events):

* :class:`MujocoLoop`: a bare loop on MuJoCo (the model of :func:`~underactuated_os.engines.mujoco.
  build_mujoco_model`, its RK4, ``mj_step(model, data, nstep)`` once per period);
* :class:`DrakeLoop`: the law as a Drake ``LeafSystem`` (a periodic discrete update that holds the torque) on a
  continuous ``MultibodyPlant`` parsed from the URDF (rotor inertia on the motor, the URDF's joint damping),
  integrated by Drake's RK3 at a fixed 0.5 ms step. Drake is optional (the ``peers`` extra); :func:`drake_available`
  says whether it is installed.

Both are built once; :meth:`run` resets the state and the controller and runs the whole experiment, so the timing
excludes the parsing and includes everything per period.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from ..exceptions import InvalidArgument

__all__ = ["DrakeLoop", "MujocoLoop", "drake_available"]


def drake_available() -> bool:
    """Whether pydrake can be imported (the optional ``peers`` extra)."""
    return importlib.util.find_spec("pydrake") is not None


def _check_setup(setup) -> None:
    if setup.launch is not None or setup.plant.payloads:
        raise InvalidArgument("setup", setup.experiment.key, "the peers run experiments without a braked launch and "
                              "without a payload", "Use a step or ramp experiment such as 'fig6a'.")


class MujocoLoop:
    """The controller of ``setup`` (an :class:`~underactuated_os.studies.paper.experiments.ExperimentSetup`) in a
    bare loop on MuJoCo, ``substeps`` RK4 steps per control period.
    """

    def __init__(self, setup, substeps: int = 4):
        import mujoco

        from ..engines.mujoco import build_mujoco_model

        _check_setup(setup)
        self.setup = setup
        self.mujoco = mujoco
        self.control_dt = float(setup.controller.dt)
        self.substeps = int(substeps)
        self.model, self.jmap = build_mujoco_model(setup.plant, timestep=self.control_dt / self.substeps)
        self.data = mujoco.MjData(self.model)

    def run(self, duration: float | None = None) -> dict[str, np.ndarray]:
        """The run from the setup's initial state: ``{"q", "v", "tau"}`` per period (the last row the final state)."""
        s, mujoco, model, data, jmap = self.setup, self.mujoco, self.model, self.data, self.jmap
        ctrl, ref = s.controller, s.reference
        n_steps = int(round((s.experiment.duration_s if duration is None else duration) / self.control_dt))
        robot = s.plant
        q_log, v_log = np.zeros((n_steps + 1, robot.nq)), np.zeros((n_steps + 1, robot.nv))
        tau_log = np.zeros((n_steps + 1, robot.n_active))
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = jmap.to_mujoco(s.q0, np.zeros(robot.nv))
        ctrl.reset()
        qpos_idx, dof_idx, act = jmap.qpos_idx, jmap.dof_idx, jmap.actuator_idx
        nstep, dt = self.substeps, self.control_dt
        for i in range(n_steps + 1):
            q, v = data.qpos[qpos_idx], data.qvel[dof_idx]  # revolute joints: MuJoCo's angles are Pinocchio's q
            x_d, xd_d, xdd_d = ref(i * dt)
            tau = ctrl.command(q, v, x_d, xd_d, xdd_d).tau
            q_log[i], v_log[i], tau_log[i] = q, v, tau
            if i == n_steps:
                break
            data.ctrl[act] = tau
            mujoco.mj_step(model, data, nstep)
        return {"q": q_log, "v": v_log, "tau": tau_log}


class DrakeLoop:
    """The controller of ``setup`` as a Drake ``LeafSystem`` on a ``MultibodyPlant`` of the same URDF (see the
    module doc). Needs pydrake (:func:`drake_available`).
    """

    def __init__(self, setup, step_s: float = 0.0005):
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import MultibodyPlant
        from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
        from pydrake.systems.framework import DiagramBuilder

        _check_setup(setup)
        robot = setup.plant
        if robot.urdf_path is None or robot.nq != robot.nv:
            raise InvalidArgument("setup", robot.name, "the Drake peer needs a URDF file and revolute or prismatic "
                                  "joints only", "Use an arm loaded from a URDF, such as arai2dof.")
        self.setup = setup
        self.control_dt = float(setup.controller.dt)
        builder = DiagramBuilder()
        plant = builder.AddSystem(MultibodyPlant(time_step=0.0))
        Parser(plant).AddModels(str(robot.urdf_path))
        root = plant.GetBodyByName(_root_link(robot)).body_frame()
        plant.WeldFrames(plant.world_frame(), root)
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(robot.model.gravity.linear, dtype=float))
        armature = np.asarray(robot.model.armature, dtype=float)
        for k, name in enumerate(robot.active_joints):
            joint = plant.GetJointByName(name)
            actuator = plant.AddJointActuator(f"motor_{name}", joint)
            actuator.set_default_gear_ratio(1.0)
            actuator.set_default_rotor_inertia(float(armature[robot.active_idx[k]]))
        plant.Finalize()
        self.q_index = np.array([plant.GetJointByName(n).position_start() for n in robot.joint_names])
        self.v_index = np.array([plant.GetJointByName(n).velocity_start() for n in robot.joint_names])
        law = builder.AddSystem(_law_system(setup.controller, setup.reference, self.q_index, self.v_index,
                                            plant.num_positions(), robot.n_active, self.control_dt))
        builder.Connect(plant.get_state_output_port(), law.get_input_port(0))
        builder.Connect(law.get_output_port(0), plant.get_actuation_input_port())
        self.plant, self.law = plant, law
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        ResetIntegratorFromFlags(self.simulator, "runge_kutta3", step_s)
        integrator = self.simulator.get_mutable_integrator()
        integrator.set_fixed_step_mode(True)
        integrator.set_maximum_step_size(step_s)

    def run(self, duration: float | None = None) -> dict[str, np.ndarray]:
        """The run from the setup's initial state: ``{"q", "v", "tau"}`` per control period."""
        s = self.setup
        duration = s.experiment.duration_s if duration is None else float(duration)
        n = int(round(duration / self.control_dt)) + 1
        self.law.start(n)
        context = self.simulator.get_mutable_context()
        context.SetTime(0.0)
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        q0 = np.zeros(self.plant.num_positions())
        q0[self.q_index] = s.q0
        self.plant.SetPositions(plant_context, q0)
        self.plant.SetVelocities(plant_context, np.zeros(self.plant.num_velocities()))
        self.law.GetMyMutableContextFromRoot(context).get_mutable_discrete_state_vector().SetZero()
        s.controller.reset()
        self.simulator.Initialize()
        self.simulator.AdvanceTo(duration)
        return self.law.logs()


def _root_link(robot) -> str:
    """The URDF link the arm is fixed to (the parent of the first joint)."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(str(robot.urdf_path)).getroot()
    children = {j.find("child").get("link") for j in tree.iter("joint")}
    roots = [link.get("name") for link in tree.iter("link") if link.get("name") not in children]
    return roots[0]


def _law_system(ctrl, reference, q_index, v_index, nq: int, r: int, control_dt: float):
    """A Drake ``LeafSystem`` that evaluates the law every ``control_dt`` and holds the torque (discrete state)."""
    from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

    class Law(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("state", BasicVector(2 * nq))
            index = self.DeclareDiscreteState(r)
            self.DeclarePeriodicDiscreteUpdateEvent(control_dt, 0.0, self._update)
            self.DeclareStateOutputPort("tau", index)
            self.i = 0

        def start(self, n: int) -> None:
            self.i = 0
            self.q, self.v, self.tau = np.zeros((n, len(q_index))), np.zeros((n, len(q_index))), np.zeros((n, r))

        def logs(self) -> dict[str, np.ndarray]:
            return {"q": self.q[: self.i], "v": self.v[: self.i], "tau": self.tau[: self.i]}

        def _update(self, context, discrete_state):
            x = self.get_input_port(0).Eval(context)
            q, v = x[q_index], x[nq + v_index]
            x_d, xd_d, xdd_d = reference(context.get_time())
            tau = ctrl.command(q, v, x_d, xd_d, xdd_d).tau
            if self.i < len(self.q):
                self.q[self.i], self.v[self.i], self.tau[self.i] = q, v, tau
                self.i += 1
            discrete_state.get_mutable_vector().SetFromVector(tau)
            return EventStatus.Succeeded()

    return Law()
