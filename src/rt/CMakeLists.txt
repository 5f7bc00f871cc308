softshape_add_module(rt
  SOURCES
    periodic_loop.cpp
    realtime_setup.cpp
    safety_supervisor.cpp
    timing_stats.cpp
  DEPS softshape::core Threads::Threads)
