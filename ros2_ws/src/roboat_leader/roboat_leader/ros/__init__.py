"""Message conversions of the leader node (imports message packages; no math)."""
