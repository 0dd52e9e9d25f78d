"""Thin, explicit wrappers over Vulkan objects: one module per concept."""
