# envgen: the random environments of the acceptance tiers are deterministic and valid (simple
# CCW rings, obstacles inside the region and apart by the tier's clearance, counts in range,
# every shape family and region kind drawn), min_feature_distance on hand-built cases, and the
# named special cases.
if(TARGET envgen)
  diffeomap_add_test(test_envgen SOURCES test_envgen.cpp LIBS envgen)
endif()
