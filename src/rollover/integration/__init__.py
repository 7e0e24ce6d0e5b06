"""The records a compiled model is called with, the Butcher tableaux and the run loops."""
