"""The command handlers of ``fuzzyevo`` (:mod:`fuzzyevo.cli` parses, these call the
library): one function per command, taking the parsed arguments and returning the
exit status."""
