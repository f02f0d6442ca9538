"""Campaigns: many SITL flights (airframe x parameters x wind x faults x seeds) from one YAML
file, on Ray Core tasks or inline, with resumable results (`sitl-campaign`, docs/campaigns.md)."""
