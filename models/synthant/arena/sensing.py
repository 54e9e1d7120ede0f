"""The arena's sensing phase: every output port from the robot's pose and the tick's noise.

Two implementations of one computation, bit for bit the same: :class:`CompiledSensing` calls
one compiled kernel per tick (:func:`synthant.sensors.kernels.sense`) over arrays built once
per episode; :class:`NumpySensing` composes the numpy sensor functions of
:mod:`synthant.sensors` (the reference, and the path when numba is not installed, where the
uncompiled kernel would be far slower than numpy). :func:`make_sensing` picks one.
"""

from __future__ import annotations

import math

import numpy as np

from neurosim.plugin import HAVE_NUMBA

from .. import sensors as S
from ..layouts import Layout
from ..popcode import angle_code, preferred_angles
from ..sensors import kernels as K
from ..sensors.fused import GEMM_FUSES, GEMV_FUSES
from .params import ArenaParams

#: the sensor ports, in the order :meth:`NumpySensing.sense` takes their arrays
PORTS = ("proximity", "camera_landmark", "camera_hue", "camera_occupancy", "camera_colour",
         "compass", "odometry", "odometry_code", "odour", "contact")


class NumpySensing:
    """The sensors of one arena layout, computed with numpy.

    Parameters
    ----------
    params : ArenaParams
        The arena's parameters (robot, camera, proximity, compass, odometry, odour).
    layout : Layout
        The built layout (size, nest, feeder, obstacles, landmark radii).

    :meth:`set_landmarks` gives the landmarks of each episode, before :meth:`sense`.
    """

    def __init__(self, params: ArenaParams, layout: Layout) -> None:
        p = params
        n_pix = p.camera.pixels
        # egocentric ray sets (camera pixels first, then the proximity rays, so one pass
        # serves both) and the obstacle edges: fixed for the layout
        fov = math.radians(p.camera.fov_deg)
        rays = np.concatenate([S.pixel_angles(n_pix, fov), np.deg2rad(p.proximity.angles_deg)])
        self._dirs_local = S.unit_vectors(rays)
        self._n_pix = n_pix
        cam = p.camera
        self._colour = (S.pixel_sectors(n_pix, cam.colour_sectors), cam.colour_sectors,
                        cam.colour_channels, cam.colour_kappa)
        oa, ob, _ = S.polygon_edges(layout.obstacles)
        self._obstacle_edges = S.Segments(oa, ob)
        self._n_obstacle_edges = len(oa)
        self._no_obstacles = np.zeros((0, len(rays)))
        self._far = np.full(len(p.proximity.angles_deg), np.inf)
        self._max_range = math.inf if p.camera.max_range is None else p.camera.max_range
        self._hue_sd_turns = p.camera.hue_noise_deg / 360.0
        self._nest = (float(layout.nest[0]), float(layout.nest[1]))
        self._feeder = (float(layout.feeder[0]), float(layout.feeder[1]))
        r = p.robot.radius
        # a landmark matters to a proximity ray only if its chord midpoint (>= its surface)
        # lies within the rim + range + its radius
        reach = r + p.proximity.range + float(layout.radii.max(initial=0.0))
        # constants of the tick loop, unpacked once per tick (cheaper than attribute chains)
        self._consts = (r, p.proximity.range, reach, math.radians(p.compass.noise_deg),
                        p.odometry.noise, p.odour.lateral, p.odour.forward, p.odour.sigma,
                        p.odour.noise, layout.width, layout.height,
                        layout.nest_radius, layout.feeder_radius)

    def set_landmarks(self, centres: np.ndarray, radii: np.ndarray, hue_turns: np.ndarray,
                      present: np.ndarray, total: int) -> None:
        """Take the landmarks of an episode.

        Parameters
        ----------
        centres, radii, hue_turns : numpy.ndarray
            ``(M, 2)``, ``(M,)``, ``(M,)``: the present landmarks, hues in turns.
        present : numpy.ndarray
            ``(M,)`` their indices among the layout's ``total`` landmarks (their noise columns
            are ``6 + present``).
        total : int
            Landmarks of the layout.
        """
        self._centres = centres
        self._radii = radii
        self._hue_turns = hue_turns
        # noise columns of the present landmarks' hues (a slice, i.e. a view, if all are)
        self._hue_cols = slice(6, 6 + total) if len(present) == total else 6 + present

    def sense(self, x0: float, y0: float, th0: float, x: float, y: float, th: float,
              noise: np.ndarray, ports: tuple[np.ndarray, ...], pose: np.ndarray) -> None:
        """Write every sensor port at pose ``(x, y, th)`` after a move from ``(x0, y0, th0)``.

        ``ports`` are the arrays of :data:`PORTS`, in that order; ``pose`` gets
        ``[x, y, wrapped th]``; ``noise`` is the tick's row of standard-normal draws.
        """
        (r, prox_range, reach, compass_sd, odo_sd, lateral, forward, sigma, odour_sd, W, H,
         nest_r, feeder_r) = self._consts
        (proximity, cam_landmark, cam_hue, cam_occupancy, cam_colour, compass, odo, odo_code,
         odour, contact) = ports
        pose[0] = x
        pose[1] = y
        pose[2] = S.wrap_angle(th)
        _, _, n_compass, n_odo, n_left, n_right = noise[:6].tolist()

        # one analytic pass over landmarks and obstacle edges for pixels + proximity rays
        P = self._n_pix
        dirs = S.world_directions(self._dirs_local, th)
        key = S.ray_circle_key(x, y, dirs, self._centres, self._radii)
        t_ob = (S.ray_segment_depth(x, y, dirs, self._obstacle_edges)
                if self._n_obstacle_edges else self._no_obstacles)
        # hues in turns (fractions of 2 pi), noise added in the same unit
        hue = self._hue_turns + self._hue_sd_turns * noise[self._hue_cols]
        hue %= 1.0
        S.camera_image(key[:, :P], t_ob[:, :P], hue, self._max_range,
                       out=(cam_landmark, cam_hue, cam_occupancy))
        S.camera_colour(cam_landmark, cam_hue, *self._colour, out=cam_colour)

        # proximity: the walls (behind everything, so only these rays need them), obstacles,
        # and the exact depth of landmarks only when one is within reach of a ray (rare)
        rays = dirs[:, P:]
        if min(x, W - x, y, H - y) < r + prox_range:
            near = S.box_depth(x, y, rays, W, H)
        else:
            near = self._far.copy()
        if self._n_obstacle_edges:
            np.minimum(near, t_ob[:, P:].min(axis=0), out=near)
        if len(key) and key[:, P:].min() < reach:
            t_lm = S.ray_circle_depth(x, y, rays, self._centres, self._radii)
            np.minimum(near, t_lm.min(axis=0), out=near)
        S.proximity_values(near, r, prox_range, out=proximity)

        theta_c = th + compass_sd * n_compass
        code = angle_code(theta_c, compass.size, out=compass)
        ds = S.step_length(x - x0, y - y0, 0.5 * (th0 + th)) * (1.0 + odo_sd * n_odo)
        odo[0] = ds
        odo[1] = theta_c % S.TWO_PI
        np.multiply(code, ds, out=odo_code)

        fx, fy = self._feeder
        left, right = S.odour_pair(x, y, th, lateral, forward, fx, fy, sigma)
        odour[0] = max(0.0, left + odour_sd * n_left)
        odour[1] = max(0.0, right + odour_sd * n_right)

        contact[0] = 1.0 if S.discs_touch((x, y), r, self._nest, nest_r) else 0.0
        contact[1] = 1.0 if S.discs_touch((x, y), r, self._feeder, feeder_r) else 0.0


class CompiledSensing(NumpySensing):
    """The same sensors as :class:`NumpySensing`, by one compiled kernel call per tick.

    The geometry is packed into the flat arrays :func:`synthant.sensors.kernels.sense` reads
    (edges once per layout, landmarks and the scratch once per episode); nothing is allocated
    per tick.
    """

    def __init__(self, params: ArenaParams, layout: Layout) -> None:
        self._n_channels = params.camera.colour_channels
        super().__init__(params, layout)
        e = self._obstacle_edges
        self._seg = np.ascontiguousarray(np.stack(
            [e.n_e[:, 0], e.n_e[:, 1], e.n_a[:, 0], e.n_a[:, 1], e.axe, e.ex, e.ey,
             e.a[:, 0], e.a[:, 1], e.b[:, 0], e.b[:, 1]]))
        self._fused_seg = GEMM_FUSES if len(e) > 1 else GEMV_FUSES
        (r, prox_range, reach, compass_sd, odo_sd, lateral, forward, sigma, odour_sd, W, H,
         nest_r, feeder_r) = self._consts
        values = {
            "robot_radius": r, "prox_range": prox_range, "reach": reach,
            "compass_sd": compass_sd, "odometry_sd": odo_sd, "odour_lateral": lateral,
            "odour_forward": forward, "odour_sigma": sigma, "odour_sd": odour_sd,
            "width": W, "height": H, "nest_x": self._nest[0], "nest_y": self._nest[1],
            "feeder_x": self._feeder[0], "feeder_y": self._feeder[1],
            # the squared touch distances, as discs_touch computes them
            "nest_touch": (r + nest_r) ** 2, "feeder_touch": (r + feeder_r) ** 2,
            "max_range": self._max_range, "hue_sd": self._hue_sd_turns,
            "colour_kappa": self._colour[3], "fov": math.radians(params.camera.fov_deg),
        }
        self._kconsts = np.array([float(values[k]) for k in K.CONSTS])
        sector, sectors, channels, _ = self._colour
        self._sector = np.ascontiguousarray(sector)
        self._sectors = int(sectors)
        self._chan = np.arange(channels) / channels  # the channel centres of von_mises_code
        self._phi = np.array(preferred_angles(params.compass.cells))
        self._fused_rot = GEMM_FUSES

    def set_landmarks(self, centres: np.ndarray, radii: np.ndarray, hue_turns: np.ndarray,
                      present: np.ndarray, total: int) -> None:
        """Take the landmarks of an episode (see :meth:`NumpySensing.set_landmarks`)."""
        super().set_landmarks(centres, radii, hue_turns, present, total)
        m = len(centres)
        self._lm = np.ascontiguousarray(np.stack(
            [centres[:, 0], centres[:, 1], radii * radii, hue_turns]).reshape(4, m))
        self._hue_col = (6 + np.asarray(present)).astype(np.intp)
        self._fused_lm = GEMM_FUSES if m > 1 else GEMV_FUSES
        self._work = np.zeros(K.work_shape(m, self._n_obstacle_edges,
                                           self._dirs_local.shape[1], self._n_channels))
        # the kernel's arguments after the noise row, up to the pose: fixed for the episode
        self._args = (self._dirs_local, self._n_pix, self._lm, self._hue_col, self._seg,
                      self._sector, self._sectors, self._chan, self._phi, self._kconsts,
                      self._fused_rot, self._fused_lm, self._fused_seg, self._work)

    def sense(self, x0: float, y0: float, th0: float, x: float, y: float, th: float,
              noise: np.ndarray, ports: tuple[np.ndarray, ...], pose: np.ndarray) -> None:
        """Write every sensor port (see :meth:`NumpySensing.sense`), in one kernel call."""
        K.sense(x0, y0, th0, x, y, th, noise, *self._args, pose, *ports)


def make_sensing(params: ArenaParams, layout: Layout,
                 compiled: bool = HAVE_NUMBA) -> NumpySensing:
    """Return the sensing of ``layout``: compiled when numba imports (or as ``compiled`` says)."""
    return (CompiledSensing if compiled else NumpySensing)(params, layout)
