"""The fast phenotype parser equals the full one: on every grammar's phenotypes, and
on mutated or hostile text (where it must hand over to the full parser)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzzing import SPECIAL, mutated

from fuzzyevo.behaviors.grammars import all_grammars, controller_grammar
from fuzzyevo.behaviors.tasks import controller_variables, get_task
from fuzzyevo.errors import FuzzyevoError
from fuzzyevo.fuzzy.language import parse_phenotype
from fuzzyevo.fuzzy.phenotype_parser import PhenotypeParser
from fuzzyevo.ge.compiled import compile_grammar, map_population
from fuzzyevo.ge.mapping import DEFAULT_LIMITS, map_genome


def _outcome(parse, text):
    try:
        return parse(text)
    except FuzzyevoError as error:
        return ("error", str(error))


@pytest.mark.parametrize("configuration", all_grammars())
def test_equal_on_random_genomes_of_every_grammar(configuration):
    task, dims, controller = configuration
    grammar = controller_grammar(task, dims, controller)
    inputs, outputs = controller_variables(get_task(task), dims, controller)
    fast = PhenotypeParser(inputs, outputs)
    rng = np.random.default_rng(len(task) * 10 + dims)
    compiled = compile_grammar(grammar)
    genomes = [rng.integers(0, 256, rng.integers(50, 201)) for _ in range(150)]
    mapped = map_population(compiled, genomes, 2, DEFAULT_LIMITS)
    for i, genome in enumerate(genomes):
        text = map_genome(grammar, genome, 2, DEFAULT_LIMITS).phenotype
        full = parse_phenotype(text, inputs, outputs)
        assert fast.parse(text) == full
        # from the derivation's terminals, without the text: the same ruleset
        from_terminals = fast.parse_terminals(compiled.terminals, mapped.terminal_ids(i))
        assert from_terminals == full
        assert from_terminals.rules == full.rules and from_terminals.inputs == full.inputs


def test_terminals_that_are_not_whole_items_go_the_long_way():
    """A grammar may split an item over terminals: the text's meaning still holds."""
    terminals = ("goal-seek-doa", "( HIGH )", "goal-dir-theta(", "LEFT", ")")
    ruleset = FAST.parse_terminals(terminals, [2, 3, 4, 0, 1])
    text = "goal-dir-theta( LEFT ) goal-seek-doa ( HIGH )"
    assert ruleset == parse_phenotype(text, INPUTS, OUTPUTS) and len(ruleset.rules) == 1


INPUTS, OUTPUTS = controller_variables(get_task("ca-gs-ra"), 3, "full")
FAST = PhenotypeParser(INPUTS, OUTPUTS)
VALID = (
    "collision-dir-theta( LEFT ) NOT ( goal-dir-phi( UP ) runaway-strength( HIGH ) ) "
    "VERY ( goal-seek-doa( HIGH ) runaway-doa( LOW ) ) goal-arrival-time( NOW ) "
    "collision-avoidance-doa( MEDIUM )"
)


def test_the_valid_example_parses_the_same():
    ruleset = FAST.parse(VALID)
    assert ruleset == parse_phenotype(VALID, INPUTS, OUTPUTS) and len(ruleset.rules) == 2


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(mutated(VALID), st.text(alphabet=SPECIAL + "LEFTUPNOTVERY( )", max_size=80)))
def test_equal_on_mutated_and_hostile_text(text):
    full = _outcome(lambda t: parse_phenotype(t, INPUTS, OUTPUTS), text)
    assert _outcome(FAST.parse, text) == full
