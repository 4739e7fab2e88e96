"""Checking a design against a spec: requirements, margins and suggested fixes."""
