"""Rigid bodies: the body table (walls and grains), grain shapes, Newton-Euler motion and the fluid-body coupling."""
