"""From route to MAVLink mission: items, autopilot profiles, densification, fence, validation."""
