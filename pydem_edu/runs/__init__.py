"""Runs: a scenario taken to its outputs (files, figures), one run or a table of them."""
