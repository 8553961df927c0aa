"""The grasp model: contacts, contact models and their cones, the grasp, linearized closure."""
