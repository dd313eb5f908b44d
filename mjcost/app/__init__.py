"""Tasks, jobs and the command line: task files, the runner, per-recording jobs, aggregate reports, the demo."""
