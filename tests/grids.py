"""Small experiment grids shared by the tests, and how to compare their databases."""

import sqlite3

TINY = """
name = "tiny"
[ge]
population = 8
generations = 4
generations_per_task = 2
[[block]]
tasks = ["ca-gs"]
dims = [2]
controllers = ["full", "monolithic"]
seeds = 2
[[block]]
tasks = ["goalseek"]
dims = [2]
controllers = ["primitive"]
seeds = [3]
"""


# Long enough (about 9 s in one process) to be killed part-way.
KILLABLE = (
    TINY.replace('name = "tiny"', 'name = "killable"')
    .replace("population = 8", "population = 16")
    .replace("generations = 4", "generations = 12")
    .replace("seeds = 2", "seeds = 3")
)


def results(path):
    """Everything a run produced, without timings: equal databases hold equal science."""
    db = sqlite3.connect(path)
    generations = db.execute(
        "SELECT r.spec_key, g.generation, g.best, g.mean, g.median, g.distinct_share, "
        "g.evaluations, g.bog_training, g.bog_validation, g.bog_phenotype, g.bog_ruleset "
        "FROM generations g JOIN runs r ON r.id = g.run_id ORDER BY 1, 2"
    ).fetchall()
    runs = db.execute(
        "SELECT spec_key, status, bor_generation, bor_validation, bor_test, "
        "bor_test_per_env, bor_phenotype, bor_ruleset FROM runs ORDER BY 1"
    ).fetchall()
    db.close()
    return generations, runs
