"""The ground floor: value types, protocols, state indices and angle helpers shared by every
layer. Imports nothing else from :mod:`sailnmpc`."""
