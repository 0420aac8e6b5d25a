"""granflow: granular-fluid physics with cavitation wall conditions."""
__version__ = "0.1.0"
