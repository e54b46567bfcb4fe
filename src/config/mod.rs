//! Validated configuration and the ROS 2 params-file loader.
