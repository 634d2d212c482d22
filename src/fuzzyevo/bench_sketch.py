"""The reference figure of ``fuzzyevo bench``: a plain, fixed numba loop of the same
kind of work as a hierarchy step, measured in the same run as the real kernels.

Machines here are shared and their speed varies from hour to hour; a kernel figure
alone cannot tell a slower machine from a slower kernel. This sketch never changes:
2D agents sense 20 obstacles (a ray test each) and 8 hazards, evaluate 43 triangular
membership terms, three primitives of 14 two-term rules and a 10-rule composite
(product implication, Center of Sums with precomputed areas and moments), fuse the
primitives by their degrees of applicability and move. The ratio of a kernel's
figure to the sketch's is what carries over from one machine to another.
"""

from __future__ import annotations

import math

import numpy as np

from fuzzyevo.jit import njit

OBSTACLES, HAZARDS, TERMS, PRIMITIVE_RULES, COMPOSITE_RULES, PRIMITIVES = 20, 8, 43, 14, 10, 3


def sketch_tables(seed: int = 0) -> tuple[np.ndarray, ...]:
    """Fixed random world and rules (the same every run)."""
    rng = np.random.default_rng(seed)
    obstacles = np.column_stack(
        [
            rng.uniform(5, 60, OBSTACLES),
            rng.uniform(-20, 20, OBSTACLES),
            rng.uniform(1, 4, OBSTACLES),
        ]
    )
    hazards = np.column_stack(
        [rng.uniform(5, 60, HAZARDS), rng.uniform(-20, 20, HAZARDS), rng.uniform(5, 12, HAZARDS)]
    )
    # term t reads feature t % 6 and is a triangle (left, peak, right) on [-1, 1]
    peaks = rng.uniform(-1, 1, TERMS)
    widths = rng.uniform(0.2, 0.8, TERMS)
    terms = np.column_stack([peaks - widths, peaks, peaks + widths])
    primitive_rules = rng.integers(0, TERMS, (PRIMITIVES, PRIMITIVE_RULES, 2))
    composite_rules = rng.integers(0, TERMS, (COMPOSITE_RULES, 2))
    # per rule: (moment, area) of its steer and speed consequents; composite: of a DOA
    primitive_sets = rng.uniform(0.05, 0.3, (PRIMITIVES, PRIMITIVE_RULES, 2, 2))
    primitive_sets[..., 0] *= rng.uniform(-1, 1, (PRIMITIVES, PRIMITIVE_RULES, 2))
    composite_sets = rng.uniform(0.05, 0.3, (COMPOSITE_RULES, 2))
    composite_target = rng.integers(0, PRIMITIVES, COMPOSITE_RULES)
    return (
        obstacles,
        hazards,
        terms,
        primitive_rules,
        composite_rules,
        primitive_sets,
        composite_sets,
        composite_target,
    )


@njit()
def sketch_steps(
    agents: int,
    steps: int,
    obstacles: np.ndarray,
    hazards: np.ndarray,
    terms: np.ndarray,
    primitive_rules: np.ndarray,
    composite_rules: np.ndarray,
    primitive_sets: np.ndarray,
    composite_sets: np.ndarray,
    composite_target: np.ndarray,
) -> float:
    """Run ``agents`` agents for ``steps`` steps each; returns a checksum."""
    features = np.zeros(6)
    degree = np.zeros(TERMS)
    doa_num = np.zeros(PRIMITIVES)
    doa_den = np.zeros(PRIMITIVES)
    checksum = 0.0
    for a in range(agents):
        x, y, heading, speed = 0.0, 0.1 * (a % 7), 0.01 * a, 0.5
        for _ in range(steps):
            fx, fy = math.cos(heading), math.sin(heading)
            nearest = math.inf
            nearest_side = 0.0
            for j in range(OBSTACLES):
                cx, cy = obstacles[j, 0] - x, obstacles[j, 1] - y
                b = cx * fx + cy * fy
                c = cx * cx + cy * cy - obstacles[j, 2] * obstacles[j, 2]
                if b > 0.0 and b * b - c >= 0.0:
                    t = b - math.sqrt(b * b - c)
                    if t < nearest:
                        nearest = t
                        nearest_side = cx * fy - cy * fx
            rx, ry = 0.0, 0.0
            for h in range(HAZARDS):
                hx, hy = x - hazards[h, 0], y - hazards[h, 1]
                d = math.sqrt(hx * hx + hy * hy)
                if 0.0 < d < hazards[h, 2]:
                    push = (1.0 - d / hazards[h, 2]) / d
                    rx += push * hx
                    ry += push * hy
            features[0] = min(1.0, nearest / 30.0) * 2.0 - 1.0
            features[1] = math.atan2(nearest_side, 1.0) / math.pi
            features[2] = math.atan2(-y, 60.0 - x) / math.pi - heading / math.pi
            features[3] = min(1.0, math.sqrt(rx * rx + ry * ry)) * 2.0 - 1.0
            features[4] = math.atan2(ry, rx) / math.pi
            features[5] = speed * 2.0 - 1.0
            for t in range(TERMS):
                v = features[t % 6]
                left, peak, right = terms[t, 0], terms[t, 1], terms[t, 2]
                if v <= left or v >= right:
                    degree[t] = 0.0
                elif v <= peak:
                    degree[t] = (v - left) / (peak - left)
                else:
                    degree[t] = (right - v) / (right - peak)
            doa_num[:] = 0.0
            doa_den[:] = 0.0
            for r in range(COMPOSITE_RULES):
                w = min(degree[composite_rules[r, 0]], degree[composite_rules[r, 1]])
                k = composite_target[r]
                doa_num[k] += w * composite_sets[r, 0]
                doa_den[k] += w * composite_sets[r, 1]
            steer_num = steer_den = speed_num = speed_den = 0.0
            for p in range(PRIMITIVES):
                doa = doa_num[p] / doa_den[p] if doa_den[p] > 0.0 else 0.0
                if doa <= 0.0:
                    continue
                for r in range(PRIMITIVE_RULES):
                    w = doa * min(
                        degree[primitive_rules[p, r, 0]], degree[primitive_rules[p, r, 1]]
                    )
                    steer_num += w * primitive_sets[p, r, 0, 0]
                    steer_den += w * primitive_sets[p, r, 0, 1]
                    speed_num += w * primitive_sets[p, r, 1, 0]
                    speed_den += w * primitive_sets[p, r, 1, 1]
            steer = steer_num / steer_den if steer_den > 0.0 else 0.0
            change = speed_num / speed_den if speed_den > 0.0 else 0.0
            heading -= 0.25 * steer
            speed = min(1.0, max(0.1, speed + 0.05 * change))
            x += speed * math.cos(heading)
            y += speed * math.sin(heading)
        checksum += x + y
    return checksum
