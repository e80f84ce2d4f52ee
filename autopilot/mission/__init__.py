"""Mission: items and their validation, the persisted store, and the transfer protocol per partner."""
