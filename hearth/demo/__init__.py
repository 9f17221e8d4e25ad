"""`hearth demo`'s machinery: which days (scenario), the child processes (supervisor), the
observation replay (observe), what is watched live (monitor), and the report read back from the
recording (report, summary, plot). The entry point is hearth/commands/demo.py."""
