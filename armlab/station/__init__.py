"""The station: its assembly, the state machine and step routines, arm control and perception."""
