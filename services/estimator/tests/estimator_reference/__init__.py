"""The estimator's hot code as it was before it was rewritten for speed, kept as the reference
the rewrite must equal (tests/test_speed_reference.py): the ESKF attitude filter, the
navigation filter and its tracker, the core's per-sample glue, the rest detector and the state
health check, as of the commit before "speed". Frozen on purpose: it is not the code that runs.
When the filters' *model* changes on purpose (noise terms, parameters), change these copies the
same way, so that the test keeps checking the one thing it is for: that the fast code computes
what the plain code computes."""
