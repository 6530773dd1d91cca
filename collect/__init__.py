"""`collect`: record teleoperated demonstrations (OAT, keyboard, SpaceMouse) as LeRobot datasets,
and benchmark task-completion time across interfaces (`collect bench`). See `collect --help`."""
