"""PyTorch side of GDPnet-rs. Module paths here are the tensor names of the Rust loader."""
