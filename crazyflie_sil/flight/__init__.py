"""Flight plans (report Tables 4-5) and the waypoint commander logic."""

from crazyflie_sil.flight.commander import Commander
from crazyflie_sil.flight.plan import FlightPlan, Waypoint, load_plan, plan_from_dict

__all__ = ["Commander", "FlightPlan", "Waypoint", "load_plan", "plan_from_dict"]
