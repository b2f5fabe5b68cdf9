"""The Python reference of the built-in robots: the rules as they were written before the
compiled definition (``agents.rules``) became the only one, kept while the tests hold
the two equal."""
