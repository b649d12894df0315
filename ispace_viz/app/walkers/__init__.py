"""The live sandbox among walkers: controllers, learned habits, the Walkers folder."""
