"""Variation and selection operators, each a small pure function of an explicit Generator.

A genome is a variable-length bit string stored as its codons: a 1-D ``int64``
array, each value the unsigned integer of ``codon_bits`` bits (most significant
bit first). Per-bit mutation flips each of those bits independently.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

Genome = np.ndarray


def random_genome(
    rng: np.random.Generator, min_codons: int, max_codons: int, codon_bits: int = 8
) -> Genome:
    """A genome of uniform length in ``[min_codons, max_codons]`` whose bits are fair coins."""
    length = int(rng.integers(min_codons, max_codons + 1))
    return rng.integers(0, 1 << codon_bits, size=length, dtype=np.int64)


def random_population(
    rng: np.random.Generator, size: int, min_codons: int, max_codons: int, codon_bits: int = 8
) -> list[Genome]:
    return [random_genome(rng, min_codons, max_codons, codon_bits) for _ in range(size)]


def tournament(rng: np.random.Generator, fitness: np.ndarray, k: int, count: int) -> np.ndarray:
    """Indices of ``count`` winners, each the fittest of ``k`` uniform draws with replacement
    (ties go to the earliest drawn)."""
    fitness = np.asarray(fitness, dtype=float)
    draws = rng.integers(0, len(fitness), size=(count, k))
    return draws[np.arange(count), np.argmax(fitness[draws], axis=1)]


def one_point_crossover(rng: np.random.Generator, a: Genome, b: Genome) -> tuple[Genome, Genome]:
    """Swap tails at an independent codon boundary in each parent.

    Cut points are uniform in ``[1, len - 1]`` (``[0, len]`` for a one-codon parent),
    so children of parents with two or more codons are never empty.
    """

    def cut(genome: Genome) -> int:
        n = len(genome)
        return int(rng.integers(1, n)) if n >= 2 else int(rng.integers(0, n + 1))

    ca, cb = cut(a), cut(b)
    return np.concatenate([a[:ca], b[cb:]]), np.concatenate([b[:cb], a[ca:]])


def bit_mutation(
    rng: np.random.Generator, genome: Genome, probability: float, codon_bits: int = 8
) -> Genome:
    """Flip each bit with ``probability``; returns a new genome."""
    if probability <= 0.0 or len(genome) == 0:
        return genome.copy()
    flips = rng.random((len(genome), codon_bits)) < probability
    weights = np.int64(1) << np.arange(codon_bits - 1, -1, -1, dtype=np.int64)
    return genome ^ (flips.astype(np.int64) @ weights)


def elites(fitness: np.ndarray, count: int) -> np.ndarray:
    """Indices of the ``count`` fittest (stable: earlier wins ties)."""
    if count <= 0:
        return np.empty(0, dtype=np.int64)
    return np.argsort(-np.asarray(fitness, dtype=float), kind="stable")[:count]


def breed(
    rng: np.random.Generator,
    population: Sequence[Genome],
    fitness: np.ndarray,
    *,
    tournament_size: int = 7,
    crossover_probability: float = 1.0,
    mutation_probability: float = 0.01,
    elite_count: int = 0,
    codon_bits: int = 8,
) -> list[Genome]:
    """One generational step: elites are copied, the rest are bred by tournament
    selection, one-point crossover of consecutive pairs, then per-bit mutation."""
    size = len(population)
    children = [population[i].copy() for i in elites(fitness, elite_count)]
    needed = size - len(children)
    parents = tournament(rng, fitness, tournament_size, needed + (needed % 2))
    offspring: list[Genome] = []
    for i in range(0, len(parents), 2):
        a, b = population[parents[i]], population[parents[i + 1]]
        if rng.random() < crossover_probability:
            a, b = one_point_crossover(rng, a, b)
        offspring += [a, b]
    children += [bit_mutation(rng, g, mutation_probability, codon_bits) for g in offspring[:needed]]
    return children
