"""Flight report: metrics (flight time, time per waypoint, overshoot, errors) and figures.

Public API: :func:`make_report` (bag → ``summary.json`` + PNGs, returns the metrics dict) and
:func:`add_report_parser` (registers the ``report`` CLI subcommand; cheap to import, the heavy
parts load only when a report is made). The parts are usable on their own: ``load`` (bag/CSV →
typed arrays, ``FlightData``, read through ``crazyflie_sil.bag.reader``),
``metrics`` (pure numpy), ``summary`` (one flight's metrics dict), ``compare`` (a second
flight, aligned at lift-off), ``figures`` (matplotlib, Agg canvas), ``synthetic`` (flights and
bags with known answers for tests and benchmarks). No ROS import here.
"""

from crazyflie_sil.analysis.report import add_report_parser, cmd_report, make_report

__all__ = ["add_report_parser", "cmd_report", "make_report"]
