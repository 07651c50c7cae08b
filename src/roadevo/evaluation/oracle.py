"""The slow, obviously-correct NumPy twin of one engine trial (for the tests).

It is built from the reference pieces, not from the engine: the NumPy sensor twin,
the CTRNN equations in :mod:`roadevo.controller.ctrnn`, the road module's on-road
test, the plain-Python kinematics and fitness functions.
"""

from __future__ import annotations

import math

import numpy as np

from roadevo._random import noise_channel_value, uniform_at_numpy
from roadevo.camera.colour_space import CAMERA_COLOUR_SPACE, to_components
from roadevo.camera.sensor import sense_numpy
from roadevo.controller.ctrnn import (N_HIDDEN, N_INPUTS, REVERSAL_THRESHOLD, decode, euler_step, motor_and_colour, outputs,
                                     reversal_rate)
from roadevo.robot.kinematics import differential_drive
from roadevo.scene.road import tile_at
from roadevo.trial.engine import NONFINITE_TRIAL_FITNESS, TRACE_COLUMNS, Environment, TrialEngine, TrialSettings
from roadevo.trial.fitness import trial_fitness, wheel_term


def oracle_trial(genome: np.ndarray, env: Environment, settings: TrialSettings = TrialSettings()):
    """(summary dict, trace (steps, len(TRACE_COLUMNS))) of one trial, step by step in NumPy."""
    engine = TrialEngine([env], settings)  # only for its world map and sky table: the sensor's data
    sensor = engine.sensor
    net = decode(genome, settings.genes)
    if net.has_reversal != settings.reversal_neuron:
        raise ValueError(f"a genome of {len(genome)} genes under trial.reversal_neuron = {settings.reversal_neuron}")
    robot = settings.robot
    hidden = np.zeros(N_HIDDEN)
    _, _, alpha, beta, gamma = motor_and_colour(outputs(net, hidden))
    if settings.perception == "grey":
        alpha = beta = gamma = 1.0 / 3.0

    def reverses(hidden_state) -> bool:
        return settings.reversal_neuron and reversal_rate(net, hidden_state) > REVERSAL_THRESHOLD

    reversed_ = reverses(hidden)
    x, y, heading = env.road.centres[0, 0], env.road.centres[0, 1], env.start_heading
    x0, y0 = x, y
    rows = []
    wheel_sum, tile, reached, left, nonfinite, steps = 0.0, 0, 0, False, False, 0
    for t in range(settings.max_steps):
        raw = sense_numpy(sensor, 0, (x, y, heading))
        if env.scene.noise_channel >= 0:
            raw[:, env.scene.noise_channel] = noise_channel_value(uniform_at_numpy(env.noise_seed, t * N_INPUTS + np.arange(N_INPUTS)),
                                                                 settings.noise_amplitude)
        if settings.colour_space != CAMERA_COLOUR_SPACE:
            raw = to_components(raw, settings.colour_space)
        mixed = raw @ np.array([alpha, beta, gamma])
        if reversed_:
            mixed = 1.0 - mixed
        hidden = euler_step(net, hidden, mixed, robot.step_s)
        m_left, m_right, a2, b2, g2 = motor_and_colour(outputs(net, hidden))
        s_left, s_right = m_left * robot.max_wheel_speed_mm_s, m_right * robot.max_wheel_speed_mm_s
        steps = t + 1
        if not all(math.isfinite(v) for v in (s_left, s_right, a2, b2, g2)):
            nonfinite = True
            break
        used = (alpha, beta, gamma)
        reversed_used = float(reversed_)
        if settings.perception == "dynamic":
            alpha, beta, gamma = a2, b2, g2
            reversed_ = reverses(hidden)
        wheel_sum += wheel_term(s_left, s_right, robot.max_wheel_speed_mm_s)
        x, y, heading = differential_drive(x, y, heading, s_left, s_right, robot.track_m, robot.step_s)
        now = tile_at(env.road, x, y, settings.on_road_radius_m)
        rows.append([t, x, y, heading, s_left, s_right, *used, float(now >= 0), now, reversed_used, *mixed])
        if now < 0:
            left = True
            break
        tile = now
        reached = max(reached, now)
        if settings.stop_at_penultimate and reached >= env.road.penultimate_tile:
            break
    d_ref = float(np.hypot(*(env.road.centres[-1] - env.road.centres[0])))
    ratio = math.hypot(x - x0, y - y0) / d_ref
    f = settings.fitness
    fitness = NONFINITE_TRIAL_FITNESS if nonfinite else trial_fitness(
        wheel_sum, ratio, tile == 0, left, f.distance_reward, f.normaliser_steps, f.first_tile_factor, f.stayed_on_road_factor)
    summary = dict(fitness=fitness, steps=steps, left_road=left, tiles_reached=reached, last_tile=tile,
                   distance_ratio=ratio, wheel_sum=wheel_sum, nonfinite=nonfinite)
    return summary, np.array(rows).reshape(-1, len(TRACE_COLUMNS))
