"""Evaluation recordings: run a frozen policy and store what the analysis needs."""
