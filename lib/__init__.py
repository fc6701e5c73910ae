"""Archistat: structural-architectural design methods as a library and a Voila app."""
