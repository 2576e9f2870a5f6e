"""Privileged oracles: experts that read the simulator's true state to produce demonstrations.

`factory.make_oracle` builds one from the `oracle:` section of a dataset preset.
"""
