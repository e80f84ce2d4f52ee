"""Mission: validation of uploaded items (by their command handlers) and the persisted store."""
