"""atla-ms."""
