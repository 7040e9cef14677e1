"""Pipelines over the library: the demo (`demo.run_demo`) and the paper's whole reproduction
(`reproduce.reproduce`). The CLI only parses their options and calls them."""
