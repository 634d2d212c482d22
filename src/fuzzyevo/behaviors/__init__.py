"""Behaviors: primitive rulesets, hierarchies, monolithic controllers, abstractions, grammars."""
