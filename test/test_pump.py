# Copyright 2026 frames_kin developers
# SPDX-License-Identifier: Apache-2.0
"""The node's Pump (frames_kin/ros/pump.py) over real DDS: every ready message taken in order,
requests answered first, and a request that arrives during a burst of samples answered between
two of them rather than after the burst."""
import random
import threading
import time

import pytest


@pytest.fixture(scope='module')
def ros(ros_context):
    return ros_context


def test_a_request_during_a_burst_is_answered_between_two_samples(ros):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import UInt32
    from std_srvs.srv import Trigger

    from frames_kin.ros.pump import Pump
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100)
    server = ros.create_node('pump_test_server')
    caller = ros.create_node('pump_test_caller')
    pump = Pump(server)
    seen, answered_after = [], []
    first, sent = threading.Event(), threading.Event()

    def on_sample(raw):
        seen.append(deserialize_message(raw, UInt32).data)
        if len(seen) == 1:                # the caller sends now, while 29 samples wait
            first.set()
            assert sent.wait(10.0)
        time.sleep(0.02)                  # a burst that lasts: the request may come in late

    def on_request(req, res):
        answered_after.append(len(seen))
        res.success = True
        return res
    pump.add_subscription(UInt32, 'pump_test/samples', qos, on_sample)
    pump.add_service(Trigger, 'pump_test/trigger', on_request)
    pub = caller.create_publisher(UInt32, 'pump_test/samples', qos)
    cli = caller.create_client(Trigger, 'pump_test/trigger')
    try:
        t_end = time.monotonic() + 20
        while pub.get_subscription_count() == 0 and time.monotonic() < t_end:
            time.sleep(0.02)
        assert cli.wait_for_service(timeout_sec=20)
        for k in range(30):               # the burst is queued before the pump starts
            pub.publish(UInt32(data=k))
        t_end = time.monotonic() + 5
        while pump.publisher_count() == 0 and time.monotonic() < t_end:
            time.sleep(0.02)
        time.sleep(0.3)                   # delivered into the pump's reader
        pump.start()
        assert first.wait(10.0)
        fut = cli.call_async(Trigger.Request())
        time.sleep(0.1)                   # most likely in the server's queue by now
        sent.set()
        ros.spin_until_future_complete(caller, fut, timeout_sec=10)
        assert fut.done() and fut.result().success
        t_end = time.monotonic() + 10
        while len(seen) < 30 and time.monotonic() < t_end:
            time.sleep(0.02)
    finally:
        sent.set()
        pump.stop()
        caller.destroy_node()
        server.destroy_node()
    assert seen == list(range(30))        # every sample, in order
    # answered within the burst (after the sample in hand, or a few more where the request
    # came in late), not after all 30
    assert len(answered_after) == 1 and 1 <= answered_after[0] < 25, answered_after
    assert pump.served == 1 and pump.taken == 30


def test_two_topics_are_handed_over_in_publication_order(ros):
    # A backlog on two topics (the node fell behind the driver): the pump takes both and hands
    # the messages over in the order they were published, not one topic drained first. Topic
    # b is added first, as the node adds imu/mag before imu/data_raw.
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import UInt32

    from frames_kin.ros.pump import Pump
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=200)
    server = ros.create_node('pump_order_server')
    caller = ros.create_node('pump_order_caller')
    pump = Pump(server)
    seen = []
    rng = random.Random(7)
    order = [rng.choice('ab') for _ in range(150)]

    def taker(topic):
        return lambda raw: seen.append((topic, deserialize_message(raw, UInt32).data))
    pump.add_subscription(UInt32, 'pump_order/b', qos, taker('b'))
    pump.add_subscription(UInt32, 'pump_order/a', qos, taker('a'))
    pubs = {t: caller.create_publisher(UInt32, f'pump_order/{t}', qos) for t in 'ab'}
    try:
        t_end = time.monotonic() + 20
        while min(p.get_subscription_count() for p in pubs.values()) == 0 and time.monotonic() < t_end:
            time.sleep(0.02)
        t_end = time.monotonic() + 5
        while min(pump.publisher_count(i) for i in (0, 1)) == 0 and time.monotonic() < t_end:
            time.sleep(0.02)
        for k, t in enumerate(order):     # queued before the pump starts: a backlog on both
            pubs[t].publish(UInt32(data=k))
        time.sleep(0.5)                   # delivered into the pump's readers
        pump.start()
        t_end = time.monotonic() + 10
        while len(seen) < len(order) and time.monotonic() < t_end:
            time.sleep(0.02)
    finally:
        pump.stop()
        caller.destroy_node()
        server.destroy_node()
    assert seen == [(t, k) for k, t in enumerate(order)]
