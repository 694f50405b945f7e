"""The ground floor: value types, protocols, state indices, angle helpers and the solve
status shared by every layer. Imports nothing else from :mod:`sailnmpc`."""
