"""MAVLink: the sans-I/O mission-transfer protocol, the pymavlink link, the uploader, the simulator."""
