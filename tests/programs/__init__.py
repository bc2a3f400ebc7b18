"""The programs (examples/, console commands, README) run end to end."""
