"""The models: blocks composed into the mechanism, the pump, their couplings and the valve-controlled baseline."""
