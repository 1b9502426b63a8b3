"""Kinematic toy pose-alignment env (no physics): a point-cloud box that moves by where and how it is pushed.

It honours the shared observation/action contract (hacman_drake/envs/spaces.py) so the full HACMan
learner can be checked for learning in minutes. Push model (deliberately simple, deterministic):
  * the gripper touches object point c (outward normal n) and moves by d = action_scale * motion;
  * engagement g = clip(-(d/|d|).n / 0.5, 0, 1): only motion into the surface moves the object;
  * the box translates by g * d_horizontal and yaws by g * (r x d)_z / (rho^2 + |r|^2), r = lever arm;
  * toy-6d only: a strong horizontal push into a side face above the centre of mass topples the box
    90 degrees over its leading bottom edge.
Reward is -mean distance between corresponding object points and their goal (paper App. A); success
when below `success_threshold`; episodes end on success, on leaving the bin (terminated) or at
`max_steps` (truncated).

The baselines' action modes (envs/action_modes.py) run here with the same push model: "regress"
pushes at the box surface point nearest the location scaled into the observed bounding box;
"delta" moves a gripper point from where it is (from above the box at reset), and pushes the
box when its motion ends inside it, at the surface point nearest where the motion began.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from hacman_drake.envs import action_modes as modes
from hacman_drake.envs.spaces import (ActionLayout, action_space, check_can_step, observation_space, validate_action,
                                      validate_primitive)


def _yaw(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


# one rotation per face of a box turned down (6 faces); a random yaw on top gives its 6-D stable poses
_FACE_DOWN = [np.eye(3), _axis_angle(np.array([1.0, 0, 0]), np.pi / 2), _axis_angle(np.array([1.0, 0, 0]), -np.pi / 2),
              _axis_angle(np.array([0, 1.0, 0]), np.pi / 2), _axis_angle(np.array([0, 1.0, 0]), -np.pi / 2),
              _axis_angle(np.array([1.0, 0, 0]), np.pi)]


class ToyPushEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, six_d: bool = False, half_extents=(0.03, 0.03, 0.03), num_object_points: int = 100,
                 num_background_points: int = 100, action_scale: float = 0.06, max_steps: int = 10,
                 success_threshold: float = 0.03, goal_translation=(0.05, 0.15), goal_yaw: float = np.pi / 4,
                 bin_half_size: float = 0.3, reward_scale: float = 1.0, seed: int | None = None,
                 object_set: str = "train", action_mode: str = "point", ee_distance_weight: float = 0.0,
                 state_obs: bool = False, primitives: tuple[str, ...] = ("push",), poke_scale: float = 0.08):
        modes.check_action_mode(action_mode)
        if ee_distance_weight and action_mode != "delta":
            raise ValueError("ee_distance_weight is the delta action mode's reward term; set action_mode=delta")
        self.action_mode, self.ee_distance_weight, self.state_obs = action_mode, float(ee_distance_weight), state_obs
        self.six_d = six_d
        self.h = np.asarray(half_extents, float)
        self.n_obj, self.n_bg = num_object_points, num_background_points
        self.n = self.n_obj + self.n_bg
        self.action_scale, self.max_steps = action_scale, max_steps
        self.success_threshold = success_threshold
        self.goal_translation, self.goal_yaw = goal_translation, goal_yaw
        self.bin_half, self.reward_scale = bin_half_size, reward_scale
        self.object_set = object_set
        # The library: push (above), and poke, a strike of poke_scale * (1 + 0.5 a) along the inward
        # normal, valid where the Drake poke is (control/primitives.PokePrimitive: side faces).
        self.layout = ActionLayout(tuple(primitives))
        self._library = None
        self.observation_space = observation_space(self.n)
        if state_obs:
            self.observation_space["state"] = modes.state_space(action_mode)
        modes.check_layout(action_mode, self.layout)
        if self.layout.num_primitives > 1:
            from hacman_drake.control.primitive import PrimitiveConfig
            from hacman_drake.control.primitives import make_library, primitive_valid

            self._primitive_valid = primitive_valid
            self._library = make_library(PrimitiveConfig(primitives=self.layout.primitives))
            self.observation_space["primitive_valid"] = gym.spaces.Box(0.0, 1.0, (self.n, self.layout.num_primitives),
                                                                       np.float32)
        self.poke_scale = poke_scale
        # Object points fill the first n_obj slots of every observation, so the space is exact:
        # action_space.sample() always names an object point.
        self.action_space = modes.mode_action_space(action_mode, action_space(self.n, self.n_obj, self.layout))
        self.gripper = np.zeros(3)
        # Starts and goals come from the episode stream, observations from a generator per episode
        # drawn from it: episode k is the same whatever the earlier episodes' lengths (as in Drake).
        self._episodes = self._rng = np.random.default_rng(seed)
        self._body_pts, self._body_nrm = self._sample_surface(4 * self.n_obj)
        self._obs: dict | None = None
        self._episode_over = self._closed = False

    # ------------------------------------------------------------------ geometry
    def _sample_surface(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """k points uniformly on the box surface (body frame) with outward normals."""
        h = self.h
        areas = np.array([h[1] * h[2], h[1] * h[2], h[0] * h[2], h[0] * h[2], h[0] * h[1], h[0] * h[1]])
        face = self._rng.choice(6, size=k, p=areas / areas.sum())
        u = self._rng.uniform(-1, 1, size=(k, 3)) * h
        axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
        u[np.arange(k), axis] = sign * h[axis]
        nrm = np.zeros((k, 3))
        nrm[np.arange(k), axis] = sign
        return u, nrm

    def _height(self, rot: np.ndarray) -> float:
        return float(np.abs(rot[2] * self.h).sum())  # support of the box along world z

    def _random_pose(self, centre_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rot = _yaw(self._rng.uniform(-np.pi, np.pi))
        if self.six_d:
            rot = rot @ _FACE_DOWN[self._rng.integers(len(_FACE_DOWN))]
        return np.array([centre_xy[0], centre_xy[1], self._height(rot)]), rot

    def goal_distance(self) -> float:
        cur = self._body_pts @ self.rot.T + self.pos
        goal = self._body_pts @ self.goal_rot.T + self.goal_pos
        return float(np.linalg.norm(goal - cur, axis=1).mean())

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        check_can_step(True, False, self._closed)
        if seed is not None:
            self._episodes = self._rng = np.random.default_rng(seed)
            self._body_pts, self._body_nrm = self._sample_surface(4 * self.n_obj)
        self._rng = self._episodes
        self.pos, self.rot = self._random_pose(self._rng.uniform(-0.1, 0.1, size=2))
        ang = self._rng.uniform(-np.pi, np.pi)
        dist = self._rng.uniform(*self.goal_translation)
        gxy = self.pos[:2] + dist * np.array([np.cos(ang), np.sin(ang)])
        if self.six_d:
            self.goal_pos, self.goal_rot = self._random_pose(gxy)
        else:
            self.goal_rot = _yaw(self._rng.uniform(-self.goal_yaw, self.goal_yaw)) @ self.rot
            self.goal_pos = np.array([gxy[0], gxy[1], self.pos[2]])
        self.steps = 0
        self._episode_over = False
        self._rng = np.random.default_rng(self._episodes.integers(2**63 - 1))  # this episode's observations
        self._obs = self._observe()
        if self.action_mode == "delta":  # start above the object, as the Drake env
            centre, half = modes.object_bbox(self._obs["points"], self._obs["object_mask"], self._obs["valid"])
            self.gripper = modes.delta_start(centre, half)[:3]
            self._add_state(self._obs)
        return self._obs, self._info(False)

    def _add_state(self, obs: dict) -> None:
        if self.state_obs:
            X = lambda p, r: np.block([[r, p[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]])  # noqa: E731
            X_WE = X(self.gripper, np.eye(3)) if self.action_mode == "delta" else None
            obs["state"] = modes.state_vector(X(self.pos, self.rot), X(self.goal_pos, self.goal_rot), X_WE)

    def _observe(self) -> dict[str, np.ndarray]:
        world_n = self._body_nrm @ self.rot.T
        visible = np.flatnonzero(world_n[:, 2] > -0.5)  # the camera never sees the bottom face
        # 4 * n_obj surface samples, at most a third of them on the bottom: always n_obj to pick
        pick = self._rng.choice(visible, size=self.n_obj, replace=len(visible) < self.n_obj)
        self._picked = pick
        k = len(pick)
        pts = np.zeros((self.n, 3), np.float32)
        nrm = np.zeros((self.n, 3), np.float32)
        flow = np.zeros((self.n, 3), np.float32)
        mask = np.zeros(self.n, np.float32)
        valid = np.zeros(self.n, np.float32)
        body = self._body_pts[pick]
        pts[:k] = body @ self.rot.T + self.pos
        nrm[:k] = world_n[pick]
        flow[:k] = body @ self.goal_rot.T + self.goal_pos - pts[:k]
        mask[:k] = 1.0
        valid[:k] = 1.0
        bg = slice(self.n_obj, self.n)
        pts[bg, :2] = self._rng.uniform(-self.bin_half, self.bin_half, size=(self.n_bg, 2))
        nrm[bg, 2] = 1.0
        valid[bg] = 1.0
        obs = {"points": pts, "normals": nrm, "flow": flow, "object_mask": mask, "valid": valid}
        self._add_state(obs)
        if self._library is not None:
            obs["primitive_valid"] = self._primitive_valid(self._library, obs)
        return obs

    def _info(self, executed: bool) -> dict[str, Any]:
        d = self.goal_distance()
        return {"success": d < self.success_threshold, "goal_distance": d, "action_executed": executed,
                "object_category": "box", "object_name": "toy-box"}

    def step(self, action: dict):
        check_can_step(self._obs is not None, self._episode_over, self._closed)
        executed = self._act(action)
        self.steps += 1
        self._obs = self._observe()
        info = self._info(executed)
        out_of_bin = bool(np.any(np.abs(self.pos[:2]) > self.bin_half))
        info["out_of_bin"] = out_of_bin
        terminated = bool(info["success"] or out_of_bin)
        truncated = (not terminated) and self.steps >= self.max_steps
        reward = -self.reward_scale * info["goal_distance"]
        if self.action_mode == "delta" and self.ee_distance_weight:
            info["ee_distance_term"] = modes.ee_distance_term(self.gripper, self._obs["points"], self._obs["object_mask"],
                                                              self._obs["valid"], self.ee_distance_weight)
            reward += self.reward_scale * info["ee_distance_term"]
        self._episode_over = terminated or truncated
        return self._obs, reward, terminated, truncated, info

    def close(self) -> None:
        self._closed = True
        super().close()

    def _act(self, action: dict) -> bool:
        """Run an action in this env's mode; True if it moved the box."""
        if self.action_mode == "regress":
            location, motion = modes.validate_regress(action)
            centre, half = modes.object_bbox(self._obs["points"], self._obs["object_mask"], self._obs["valid"])
            contact, _, _ = modes.regress_contact(location, centre, half)
            c, n = self._nearest_surface(contact)
            return self._push(c, n, self.action_scale * motion)
        if self.action_mode == "delta":
            d = self.action_scale * modes.validate_delta(action)
            start, self.gripper = self.gripper, self.gripper + d
            inside = np.all(np.abs(self.rot.T @ (self.gripper - self.pos)) < self.h)
            if not inside:
                return False
            c, n = self._nearest_surface(start)
            return self._push(c, n, d)
        idx, motion = validate_action(action, self._obs, self.layout)
        k = validate_primitive(action, self.layout)
        c, n = self._obs["points"][idx].astype(float), self._obs["normals"][idx].astype(float)
        params, _ = self.layout.split(motion, k)
        if self.layout.primitives[k] == "poke":
            valid = self._obs["primitive_valid"][idx, k] > 0.5
            return bool(valid) and self._push(c, n, -n * self.poke_scale * (1.0 + 0.5 * float(params[0])))
        return self._push(c, n, self.action_scale * params)

    def _nearest_surface(self, p_W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The box face point nearest p (world) on the face p lies most beyond, and its outward normal."""
        u = self.rot.T @ (np.asarray(p_W, float) - self.pos)
        axis = int(np.argmax(np.abs(u) / self.h))
        sign = 1.0 if u[axis] >= 0 else -1.0
        c = np.clip(u, -self.h, self.h)
        c[axis] = sign * self.h[axis]
        n = np.zeros(3)
        n[axis] = sign
        return self.rot @ c + self.pos, self.rot @ n

    def _push(self, c: np.ndarray, n: np.ndarray, d: np.ndarray) -> bool:
        norm = np.linalg.norm(d)
        if norm < 1e-6:
            return False
        g = float(np.clip(-(d / norm) @ n / 0.5, 0.0, 1.0))
        if g <= 0:
            return False
        d_h = np.array([d[0], d[1], 0.0])
        if self.six_d and self._topples(c, n, d_h, g):
            return True
        r = c - self.pos
        r[2] = 0.0
        rho2 = float((self.h ** 2).sum()) / 3.0
        dyaw = float(np.clip(g * (r[0] * d_h[1] - r[1] * d_h[0]) / (rho2 + r @ r), -0.6, 0.6))
        self.rot = _yaw(dyaw) @ self.rot
        self.pos = self.pos + g * d_h
        return True

    def _topples(self, c: np.ndarray, n: np.ndarray, d_h: np.ndarray, g: float) -> bool:
        """Strong push into a side face above the centre of mass: roll 90 deg over the leading edge."""
        horiz = np.linalg.norm(d_h)
        high = c[2] - self.pos[2] > 0.4 * self._height(self.rot)
        if not (high and abs(n[2]) < 0.5 and g > 0.5 and horiz > 0.5 * self.action_scale):
            return False
        u = d_h / horiz
        ahead = float(np.abs(u @ self.rot * self.h).sum())  # support of the box along the push
        old_h = self._height(self.rot)
        self.rot = _axis_angle(np.cross([0.0, 0.0, 1.0], u), np.pi / 2) @ self.rot
        self.pos = self.pos + (ahead + old_h) * u
        self.pos[2] = self._height(self.rot)
        return True


VARIANT_CONFIGS = {"toy-planar": dict(max_steps=10), "toy-6d": dict(max_steps=10)}


def make_variant(variant: str, seed: int | None = None, **overrides: Any) -> gym.Env:
    """Factory named in hacman_drake.envs.VARIANTS: "toy-planar" or "toy-6d"."""
    if variant not in ("toy-planar", "toy-6d"):
        raise KeyError(f"toy env has variants 'toy-planar' and 'toy-6d', not {variant!r}")
    kwargs: dict[str, Any] = {"six_d": variant == "toy-6d", **VARIANT_CONFIGS[variant]}
    if variant == "toy-6d":
        kwargs["half_extents"] = (0.05, 0.035, 0.02)
    physical = ("contact", "motion", "contact_offset")  # options the kinematic toy has no model for
    bad = {k: overrides[k] for k in physical if k in overrides and overrides[k] != getattr(ActionLayout(), k)}
    if bad:
        raise ValueError(f"the toy env models 3-D pushes at a point (and pokes); {bad} needs a Drake variant")
    kwargs.update({k: v for k, v in overrides.items() if k not in physical})
    return ToyPushEnv(seed=seed, **kwargs)
