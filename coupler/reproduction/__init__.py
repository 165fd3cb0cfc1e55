"""The reproduction of the paper: compact results of the campaign's runs
(:mod:`~coupler.reproduction.collect`, :mod:`~coupler.reproduction.results`), the paper's
findings (:mod:`~coupler.reproduction.claims`) and how each is judged
(:mod:`~coupler.reproduction.rules`), and the report that
regenerates docs/reproduction.md from them (:mod:`~coupler.reproduction.report`)."""
