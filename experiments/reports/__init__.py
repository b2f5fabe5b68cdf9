"""Presentation of stored results: the Markdown report and its tables, its plots and the
density section."""
