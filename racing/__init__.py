"""The racing suite: five cars on a top-down pymunk track (built in a later issue)."""
