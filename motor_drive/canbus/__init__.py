"""The drive <-> host boundary (DESIGN.md §5): CANopen CiA 402 over python-can + canopen."""
