"""Controller sweeps on Ray: a sweep file's cases (spec), one case's run (cases), the tasks and the
results table (runner), the robustness report (report), the `sweep` command (cli)."""
