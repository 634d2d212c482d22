"""Grammars in the paper's style (its Figures 3 and 4), generated from variables.

The rule production repeats its recursive alternative, as in the paper, to bias
derivations towards several rules; antecedents may be conjoined, VERY- or
NOT-hedged; consequents may be conjoined or VERY-hedged. Each variable gets a
nonterminal of its own name whose alternatives are ``name( TERM )``.
"""

from __future__ import annotations

from collections.abc import Sequence

from fuzzyevo.fuzzy.variables import Variable


def ruleset_grammar(
    inputs: Sequence[Variable], outputs: Sequence[Variable], rule_bias: int = 2
) -> str:
    """BNF text for rulesets whose conditions test ``inputs`` and whose consequents
    set ``outputs``; ``rule_bias`` copies of the recursive rule alternative."""
    lines = [
        "<rule> ::= "
        + "\n         | ".join(
            ["<antecedent> <consequent> <rule>"] * rule_bias + ["<antecedent> <consequent>"]
        )
    ]
    antecedent = ["<antecedent> <antecedent>", "VERY ( <antecedent> )", "NOT ( <antecedent> )"]
    antecedent += [f"<{v.name}>" for v in inputs]
    lines.append("<antecedent> ::= " + "\n               | ".join(antecedent))
    consequent = ["<consequent> <consequent>", "VERY ( <consequent> )"]
    consequent += [f"<{v.name}>" for v in outputs]
    lines.append("<consequent> ::= " + "\n               | ".join(consequent))
    for variable in (*inputs, *outputs):
        pad = " " * (len(variable.name) + 3)
        lines.append(
            f"<{variable.name}> ::= "
            + f"\n{pad}| ".join(f"{variable.name}( {t.name} )" for t in variable.terms)
        )
    return "\n\n".join(lines) + "\n"
