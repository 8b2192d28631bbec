"""The sensing-control loop's environment parts: episodes, network state and reward."""
