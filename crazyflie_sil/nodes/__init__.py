"""The ROS 2 node graph: thin rclpy adapters, each moving messages in and out of one core object.

=============  ==========================================  =================================
node           core object                                 entry point
=============  ==========================================  =================================
``plant``      :class:`crazyflie_sil.model.Plant`          ``crazyflie_sil.nodes.plant:main``
``sensors``    :class:`crazyflie_sil.sensing.estimator.Sensors`  ``…nodes.sensors:main``
``controller`` :class:`crazyflie_sil.sim.onboard.OnboardController`  ``…nodes.controller:main``
``commander``  :class:`crazyflie_sil.flight.commander.Commander`  ``…nodes.commander:main``
``recorder``   :class:`crazyflie_sil.bag.writer.BagWriter`  ``…nodes.recorder:main``
=============  ==========================================  =================================

Only this package (and ``crazyflie_sil.launch``) imports rclpy. Topics, rates and the lockstep
protocol are design.md §4–§6; :mod:`.wire` lists the topics and QoS, :mod:`.base` the start
gate and the per-process ``main``. ``crazyflie_sil.launch.run_graph`` starts the five.
"""
