"""Shared test harnesses: verification-only code the renderer never imports."""
