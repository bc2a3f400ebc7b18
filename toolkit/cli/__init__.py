"""The command-line programs (the only place that parses text or talks to a user)."""
