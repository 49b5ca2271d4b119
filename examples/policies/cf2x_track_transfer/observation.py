"""rotorgym's observation, built outside rotorgym from a state estimate (numpy only; it
does not import rotorgym). Written by rotorgym.export.observation_module (rotorgym
0.1.0) for the environment keywords in ENV_KWARGS.

    obs, memory = build(estimate, setpoint, last_action, memory)

estimate: a dict, all in world NED / body FRD: "position" (m), "velocity" (m/s),
"quaternion" ([w, x, y, z], attitude body FRD -> world NED), "rates" (gyro p, q, r, rad/s).
setpoint: the reference position (NED, m) of a set point at rest; or a dict with
"position", "velocity" (m/s) and "preview" (the reference positions at t + PREVIEW_TIMES,
shape (4, 3)) for a moving reference. last_action: the action last given to the policy's
plant (the policy's previous output; zeros at the start). memory: what the observation
keeps between steps, returned for the next call: None at the episode's first call (the
reset), then what the previous call returned. With a delay d > 0 (OBSERVATION_DELAY, the
environment's observation_delay, unless delay= says otherwise) it holds the last d
observations, and build returns the one of d calls ago (the first call's until then), as the
environment does. The delay stands for the latency of a state estimate: an estimate that
already arrives late on the drone is built with delay=0, not delayed a second time.
"""

import numpy as np

ENV_KWARGS = {'action_mode': 'ctbr', 'airframe': 'cf2x', 'estimator': 'mocap', 'imu': 'bmi088', 'inner_loop': 'crazyflie', 'randomize': {'action_delay': [0, 1], 'attitude_gain_scale': 0.3, 'f_max': 0.2, 'inertia': 0.2, 'loop_rate': [250.0, 500.0], 'mass': 0.2, 'motor_time_constant': [0.04, 0.15], 'rate_gain_scale': 0.3, 'yaw_rate_loop': [0, 1]}}
OBS_DIM = 34
OBS_HIGH = np.array([10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0, 1.0, 1.0, 1.0, 1.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0, 10.0], dtype=np.float32)
PREVIEW_TIMES = (0.1, 0.25, 0.5, 1.0)
VELOCITY_SCALE = 0.5
RATE_SCALE = 0.25
OBSERVATION_DELAY = 0


def rotation(quaternion):
    """The rotation matrix of a quaternion [w, x, y, z] (normalized here)."""
    w, x, y, z = np.asarray(quaternion, dtype=np.float64) / np.linalg.norm(quaternion)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def build(estimate, setpoint, last_action, memory=None, delay=None):
    """(observation float32 (OBS_DIM,), memory) for one control step."""
    delay = OBSERVATION_DELAY if delay is None else int(delay)
    p = np.asarray(estimate["position"], dtype=np.float64)
    v = np.asarray(estimate["velocity"], dtype=np.float64)
    rates = np.asarray(estimate["rates"], dtype=np.float64)
    if isinstance(setpoint, dict):
        ref = np.asarray(setpoint["position"], dtype=np.float64)
        ref_velocity = np.asarray(setpoint.get("velocity", np.zeros(3)), dtype=np.float64)
        preview = np.asarray(setpoint.get("preview", np.tile(ref, (len(PREVIEW_TIMES), 1))), dtype=np.float64)
    else:
        ref = np.asarray(setpoint, dtype=np.float64)
        ref_velocity = np.zeros(3)
        preview = np.tile(ref, (len(PREVIEW_TIMES), 1))
    obs = np.concatenate(
        [
            p - ref,
            (v - ref_velocity) * VELOCITY_SCALE,
            rotation(estimate["quaternion"]).reshape(9),
            rates * RATE_SCALE,
            np.asarray(last_action, dtype=np.float64).reshape(4),
            (preview.reshape(len(PREVIEW_TIMES), 3) - p).reshape(-1),
        ]
    ).astype(np.float32)
    obs = np.clip(obs, -OBS_HIGH, OBS_HIGH)
    if delay == 0:
        return obs, memory
    queue = [obs] * delay if memory is None else list(memory)
    queue.append(obs)
    return queue.pop(0), tuple(queue)
