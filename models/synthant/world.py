"""The pymunk world of the arena: a differential-drive robot among walls, landmarks and obstacles.

Units are SI (m, kg, s); the world is seen from above, so there is no gravity. The robot is a
dynamic disc driven the way pymunk's top-down ``examples/tank.py`` does it: a kinematic
*control body* is joined to the robot by a :class:`pymunk.PivotJoint` and a
:class:`pymunk.GearJoint` with ``max_bias = 0``, so each joint only matches velocities, up to
``max_force`` / ``max_torque`` (the grip of the wheels). Setting the control body's velocity
and angular velocity commands the robot, and the contact solver still stops it at walls,
obstacles and landmarks; writing the robot's own velocity would fight the solver.

Walls are thick static segments outside ``[0, W] x [0, H]`` (thick, so nothing can tunnel
through them), landmarks are static circles, obstacles static convex polygons. Nest and feeder
are sensor discs that collide with nothing (they exist for drawing; contact is computed
analytically by the arena). The space is rebuilt from the layout at every episode start:
Chipmunk caches contact impulses, so rebuilding (rather than moving shapes) makes each episode
depend only on its layout and start pose. Checkpoints pickle the whole world, cached arbiters
included, which continues bit-identically.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
from pydantic import Field, NonNegativeFloat, PositiveFloat

from neurosim.plugin import Params

from .layouts.resolved import Layout

#: collision categories (pymunk ShapeFilter bits)
CAT_ROBOT, CAT_WALL, CAT_LANDMARK, CAT_OBSTACLE, CAT_ZONE = 1, 2, 4, 8, 16


class RobotParams(Params):
    """The robot body.

    Attributes
    ----------
    radius : float
        Disc radius, 0.035 m (e-puck/Khepera class, docs/model.md §1.1).
    mass : float
        0.2 kg; only the ratio to ``physics.max_force`` matters.
    """

    radius: PositiveFloat = 0.035
    mass: PositiveFloat = 0.2


class PhysicsParams(Params):
    """Physics stepping.

    Attributes
    ----------
    substeps : int
        Physics steps per tick, each ``dt / substeps`` long (4: 8.3 ms at dt = 1/30 s, 1.25 mm
        of travel at full speed).
    iterations : int
        Chipmunk solver iterations per step (fixed, for determinism).
    max_force : float
        Largest force (N) the wheels exert to track the commanded velocity: 10 N lets a 0.2 kg
        robot reach full speed within one substep, while a wall still wins.
    max_torque : float
        Largest torque (N m) to track the commanded turn rate.
    friction : float
        Contact friction of robot and surfaces. 0: the robot slides along a wall it pushes
        against (the component into the wall is removed), which is how the prototype's point
        robot behaved and avoids sticking in corners.
    collision_slop : float
        Allowed overlap (m); pymunk's default of 0.1 assumes pixels and would be 10 cm here.
    wall_thickness : float
        Thickness of the boundary walls (m).
    """

    substeps: int = Field(default=4, ge=1)
    iterations: int = Field(default=10, ge=1)
    max_force: PositiveFloat = 10.0
    max_torque: PositiveFloat = 1.0
    friction: NonNegativeFloat = 0.0
    collision_slop: NonNegativeFloat = 1e-4
    wall_thickness: PositiveFloat = 0.5


class World:
    """The pymunk space of one episode.

    Parameters
    ----------
    layout : Layout
        Arena geometry.
    positions : numpy.ndarray
        ``(L, 2)`` current landmark centres.
    present : numpy.ndarray
        ``(L,)`` bool: which landmarks are in the arena.
    robot, physics : RobotParams, PhysicsParams
        Body and stepping parameters.
    """

    def __init__(self, layout: Layout, positions: np.ndarray, present: np.ndarray,
                 robot: RobotParams, physics: PhysicsParams):
        self.substeps = physics.substeps
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.iterations = physics.iterations
        space.collision_slop = physics.collision_slop
        # an active robot must never fall asleep: keep sleeping off (the default) explicitly
        space.sleep_time_threshold = math.inf
        static = space.static_body
        mu = physics.friction

        def surface(shape, category):
            shape.friction = mu
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=category)
            return shape

        def add_static(shape, category):
            space.add(surface(shape, category))

        w, h, t = layout.width, layout.height, physics.wall_thickness / 2.0
        corners = [(-t, -t), (w + t, -t), (w + t, h + t), (-t, h + t)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            add_static(pymunk.Segment(static, a, b, t), CAT_WALL)
        for j in np.flatnonzero(present):
            x, y = positions[j]
            add_static(pymunk.Circle(static, float(layout.radii[j]), (float(x), float(y))),
                       CAT_LANDMARK)
        for poly in layout.obstacles:
            add_static(pymunk.Poly(static, [(float(v[0]), float(v[1])) for v in poly]),
                       CAT_OBSTACLE)
        for centre, radius in ((layout.nest, layout.nest_radius),
                               (layout.feeder, layout.feeder_radius)):
            zone = pymunk.Circle(static, float(radius), (float(centre[0]), float(centre[1])))
            zone.sensor = True
            zone.filter = pymunk.ShapeFilter(categories=CAT_ZONE, mask=0)
            space.add(zone)

        body = pymunk.Body(robot.mass, pymunk.moment_for_circle(robot.mass, 0.0, robot.radius))
        shape = surface(pymunk.Circle(body, robot.radius), CAT_ROBOT)
        control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        space.add(body, shape, control)
        pivot = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias = 0.0  # match velocities only, never pull the robot back to the anchor
        pivot.max_force = physics.max_force
        gear = pymunk.GearJoint(control, body, 0.0, 1.0)
        gear.max_bias = 0.0
        gear.max_force = physics.max_torque
        space.add(pivot, gear)
        self.space, self.body, self.control = space, body, control

    def set_pose(self, x: float, y: float, heading: float) -> None:
        """Place the robot (at rest) at ``(x, y)`` facing ``heading``."""
        for b in (self.body, self.control):
            b.position = (x, y)
            b.angle = heading
            b.velocity = (0.0, 0.0)
            b.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(self.body)

    def drive(self, v: float, omega: float, dt: float) -> None:
        """Drive for one tick at forward speed ``v`` (m/s) and turn rate ``omega`` (rad/s).

        The commanded velocity points along the mid-tick heading ``theta + omega dt / 2``:
        a straight chord of the arc the robot turns through during the tick, which is exact to
        O((omega dt)^2) in length and direction, with one velocity update per tick instead of
        one per substep.

        Chipmunk integrates positions at the start of a step and solves the joints after, so a
        new command takes effect one substep late: the first substep of a tick still moves at
        the previous tick's velocity (a motor latency of ``dt / substeps``, 8 ms by default).
        At a steady command the robot advances exactly ``v dt`` per tick.
        """
        heading = self.body.angle + 0.5 * omega * dt
        self.control.velocity = (v * math.cos(heading), v * math.sin(heading))
        self.control.angular_velocity = omega
        h = dt / self.substeps
        step = self.space.step
        for _ in range(self.substeps):
            step(h)

    def pose(self) -> tuple[float, float, float]:
        """Return ``(x, y, heading)``; heading is unwrapped (continuous over turns)."""
        x, y = self.body.position
        return x, y, self.body.angle
