"""The Search-Approach-Grasp mission (paper Sec. III): geometry, perception, tree leaves."""
