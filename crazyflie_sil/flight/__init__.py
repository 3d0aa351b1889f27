"""Flight plans (report Tables 4-5), the waypoint commander logic and the flight status."""

from crazyflie_sil.flight.commander import Commander
from crazyflie_sil.flight.plan import FlightPlan, Waypoint, load_plan, plan_from_dict
from crazyflie_sil.flight.status import Status, end_of_flight

__all__ = ["Commander", "FlightPlan", "Status", "Waypoint", "end_of_flight", "load_plan",
           "plan_from_dict"]
