"""Analysis: drawing and writing what evaluation computes: tables, figures, plots, the report,
the files of Tests I and II, top-down pictures and trial videos."""
