"""The controller: one episode's record, the follower that executes a visual plan, and the `execute` stage."""
