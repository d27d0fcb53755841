# Tests: one GoogleTest executable per folder under tests/, each linking the library it tests.
# Files are picked up by glob, so adding tests/<folder>/test_x.cpp needs no edit here.

# The libFuzzer build (clang, the `fuzz` preset, scripts/fuzz.sh): only the fuzz targets, with
# the project's libraries instrumented (tests/fuzz/CMakeLists.txt, docs/fuzzing.md).
option(DUALARM_FUZZ "Build the libFuzzer targets of tests/fuzz instead of the tests (clang only)" OFF)
if(DUALARM_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

find_package(GTest REQUIRED)
include(GoogleTest)

# Unity builds of the test executables (batches of 4 files): the tests share gtest's and Eigen's
# instantiations, which halves their compile time (most of the suite's build). Each test file
# keeps its helpers in an anonymous namespace with names of its own.
option(DUALARM_TEST_UNITY "Compile the tests as unity batches (faster builds)" ON)
# (A precompiled header of GoogleTest and Eigen was tried and measured: it cost more to build,
# 7.5 s per executable, than it saved.) DUALARM_TEST_TARGET: no UBSan on the tests' own code
# under the sanitizer preset (top-level CMakeLists.txt).
function(dualarm_test_unity target)
  set_target_properties(${target} PROPERTIES DUALARM_TEST_TARGET ON)
  if(DUALARM_TEST_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  endif()
endfunction()

# Two tiers: every test is labelled `fast` or `full` (besides its folder's label). `full` are the
# tests that took 0.9 s or more each in a Release run (ctest -j2 on the 2-core CI machine, measured
# with --output-junit); the rest, `ctest -L fast` (scripts/test.sh --fast), take about a minute in
# Release. A plain `ctest` (scripts/test.sh, .ci/run) runs both. GoogleTest filter patterns
# (Suite.Test, `*` for every parameter); a test that grows slow belongs here.
set(DUALARM_FULL_TESTS
  DeadTimes/RandomTargets.AllConvergeWithin20s/*
  Detector.EveryKnownFamilyConstructs
  Detector.UnknownFamilyAndBadParametersThrow
  GraspFaults.BucketSlipIsDetectedWithin20msInEveryPhase
  GraspFaults.SlipWhileHoldingIsDetectedWithin20ms
  GraspFaults.SlipWhileTiltedIsDetectedWithin20ms
  GraspScenarios.OnlineWeightEstimateConvergesToTheLoad
  GraspScenarios.SinusoidWithALooseLoadCompletesAndCompensationHelps
  GraspScenarios.TiltFailsWithoutLoadCompensationAndHoldsWithIt
  GraspSim.LockstepRunsAreByteIdenticalAndLogTheObject
  HscFixture.ConnectTimesOutWithAClearMessage
  JitterLoad.IdleThenLoadedSideBySide
  JitterLoad.StressNgIsStartedStoppedAndAnEarlyExitIsAnError
  JitterLoad.TheCommandLineRefusesBadLoadsAndRunsBesideAFakeStressNg
  Locate.SearchFindsPlanesOutOfViewFromTheObservationPose
  Locate.TheLargeBallsHardestPlacementsAlignWithTheTwoPlaneEstimate
  Locate.UsesTheRobotConfigsCameraIntrinsics
  Mission.NonFiniteForceSamplesHoldAndNeverReachTheRobot
  Mission.ReplayingARecordedOperatorGivesTheIdenticalLog
  Mission.TheCommandLineRunsTheWholeScenarioWithGroundTruthVision
  MissionPick.LocatesGraspsAndRunsTheSetpointsSequence
  ProbeFtRdt.MeasuresRateLossAndTheWrenchOfASimulatedSensor
  RdtFixture.StartRequestsStreamingAndTheNewestRecordWins
  RealImages.EdgeRefinementStaysNearTheUnrefinedCorners
  Report.InjectedFaultsFromTheSidecarAreDrawn
  Run.CyclesUntilStoppedAndWritesTheLog
  RunCheck.AFailedRealtimeStepRefusesWhenEnforced
  RunCheck.ARobotThatDoesNotAnswerRefusesNamingIt
  Sim.NoSustainedOscillationAfterConvergence
  Sim.OscillationDetectorFlagsAnOverGainedLoop
  Sim.TelemetryHasOneCompleteRowPerCycleAndMatchesTheSummary
  SkeletonLink.RejectsABadConfig
  SkeletonLinkFixture.LossAfterTheTimeoutEvenWhenOnlyStaleFramesArrive
  SkeletonStreamServer.EndToEndThroughTheDriverInEveryLayout
  SpscRing.FifoBoundedAndSafeAcrossThreads
  Synthetic.PlanePoseAtHalfAMetre
  Synthetic.VoteNeverFlipsWhereSingleTagsDo
  Synthetic.WholePixelShortcutGivesTheSameFrames
  TableI/LocateEveryObject.AlignsAtRandomReachablePlacements/*
  TableI/MissionEveryObject.TheWholeScenarioCompletes/*
  TableI/SetpointObjects.FollowTheSequenceWithTheSqueezeRegulated/*
  TaskControl.EveryJointDrivenBeyondEitherLimitNeverCrossesIt
  TaskControl.KinematicIterationConvergesForWellConditionedRandomTargets
  TaskControl.KinematicIterationNearSingularTargetsStillDescends
  WireSim.ARobotThatStopsAnsweringIsDeclaredLostAfterTheTimeoutAndTheCycleHolds
  WireSim.AStoppedSensorStreamIsDetectedByTheGraspMonitor
  WireSim.CorruptDuplicatedReorderedAndSpoofedDatagramsAreDroppedAndTheGraspHolds
  WireSim.GraspAgreesWithLockstep
  WireSim.ReachConvergesLikeLockstep
  WireSim.SensorsOnCanGraspLikeLockstepAndASilentSensorIsDetected
  ZeroAlloc.RealtimeRunnerCycle
  ZeroAllocGrasp.SetpointsScenarioThenInjectedFaults
  ZeroAllocLocate.ServoCycleWithBothCameraPipelinesRunning
  ZeroAllocMission.EveryStateAndTransitionWithAllThreadsRunning
  ZeroAllocSkeleton.UdpSkeletonSourceRead
  ZeroAllocVision.CycleWithTheVisionPipelineRunning
  ZeroAllocWire.GraspCycleThroughTheUdpDriversWithWireFaults
)
list(JOIN DUALARM_FULL_TESTS ":" DUALARM_FULL_FILTER)

# Registers the tests of an executable in two discovered sets (gtest_discover_tests TEST_FILTER):
# the `fast` ones and the DUALARM_FULL_TESTS ones. The labels go on through a CTest include file,
# since gtest_discover_tests's PROPERTIES cannot carry a list (LABELS "folder;fast").
function(dualarm_discover_tests target label)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${DUALARM_FULL_FILTER}"
                       TEST_LIST ${target}_FAST PROPERTIES LABELS fast)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_FILTER "${DUALARM_FULL_FILTER}"
                       TEST_LIST ${target}_FULL PROPERTIES LABELS full)
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
  file(WRITE "${script}" "foreach(tier fast full)
  string(TOUPPER \${tier} tier_set)
  foreach(t IN LISTS ${target}_\${tier_set})
    set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${label};\${tier}\")
  endforeach()
endforeach()
")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()

function(dualarm_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  set(target dualarm_${folder}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main dualarm_warnings)
  target_compile_definitions(${target} PRIVATE DUALARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             DUALARM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  dualarm_test_unity(${target})
  dualarm_discover_tests(${target} ${folder})
endfunction()

dualarm_test_folder(control dualarm::control)
dualarm_test_folder(config dualarm::config)
dualarm_test_folder(hostsim dualarm::hostsim)
dualarm_test_folder(firmware dualarm::firmware)
dualarm_test_folder(sim dualarm::sim dualarm::tools)
dualarm_test_folder(tools dualarm::tools)
dualarm_test_folder(drivers dualarm::drivers)
dualarm_test_folder(vision dualarm::vision dualarm::hostsim)
# End-to-end over the wire protocols: drivers against the hostsim servers, and the executive.
dualarm_test_folder(wire dualarm::tools)

# Every fuzz seed and kept crash, replayed through the fuzz targets' bodies (tests/fuzz/).
add_subdirectory(fuzz)

# The real-time-safety test: its own executable, because it interposes malloc/free/new/delete and
# pthread_mutex_lock for the whole process (tests/rt/alloc_interposer.cpp).
file(GLOB rt_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rt/*.cpp)
if(rt_sources)
  add_executable(dualarm_rt_tests ${rt_sources})
  target_link_libraries(dualarm_rt_tests PRIVATE dualarm::sim GTest::gtest GTest::gtest_main
                        dualarm_warnings ${CMAKE_DL_LIBS})
  # The interposer stays a translation unit of its own (it replaces malloc and friends).
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/rt/alloc_interposer.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  dualarm_test_unity(dualarm_rt_tests)
  dualarm_discover_tests(dualarm_rt_tests rt)
endif()

# The layering test (docs/architecture.md): every include points one way (control/ reaches only
# control/; firmware/ never hostsim/, sim/ or tools/; ...), and the firmware library's link
# closure holds no hostsim, sim or tools target. Each check is run once on a fixture that breaks
# it, to show that it fails when it must.
include(${CMAKE_CURRENT_SOURCE_DIR}/layering/link_closure.cmake)
dualarm_link_closure(dualarm_firmware DUALARM_FIRMWARE_LINK_CLOSURE)
list(JOIN DUALARM_FIRMWARE_LINK_CLOSURE "\n" _closure_text)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/layering/firmware_links.txt "${_closure_text}\n")
add_test(NAME layering.IncludesPointOneWay
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.cmake)
add_test(NAME layering.FirmwareLinksNoHostsimTarget
         COMMAND ${CMAKE_COMMAND} -DLINKS=${CMAKE_CURRENT_BINARY_DIR}/layering/firmware_links.txt
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_links.cmake)
add_test(NAME layering.CatchesAWrongInclude
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/layering/fixture
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.cmake)
set_tests_properties(layering.CatchesAWrongInclude PROPERTIES PASS_REGULAR_EXPRESSION
  "includes that point the wrong way:.*control/src/bad.cpp.*must not include firmware/.*firmware/src/bad.cpp.*must not include hostsim/")
add_test(NAME layering.CatchesAHostsimLink
         COMMAND ${CMAKE_COMMAND} -DLINKS=${CMAKE_CURRENT_SOURCE_DIR}/layering/fixture/bad_links.txt
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_links.cmake)
set_tests_properties(layering.CatchesAHostsimLink PROPERTIES PASS_REGULAR_EXPRESSION "the firmware library links dualarm_hostsim")
set_tests_properties(layering.IncludesPointOneWay layering.FirmwareLinksNoHostsimTarget layering.CatchesAWrongInclude
                     layering.CatchesAHostsimLink PROPERTIES LABELS "layering;fast")

# Behaviour pinned: the lockstep logs of a few scenarios (free motion, a grasp with a slip, locate,
# pick, the whole scenario) with a fixed seed must hash as tests/data/scenario_hashes.txt says
# (scripts/scenario_hashes.sh; a change that alters them must say why in its commit and re-pin).
# Under the sanitizers (where the rendered cameras make locate, pick and the whole scenario take
# minutes: 160 s of the suite) only the two without cameras; they hash the same in both builds.
if(DUALARM_SANITIZE)
  set(DUALARM_PINNED_SCENARIOS reach grasp-slip)
else()
  set(DUALARM_PINNED_SCENARIOS reach grasp-slip locate pick mission)
endif()
add_test(NAME determinism.PinnedScenarioHashes
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/scenario_hashes.sh --check ${PROJECT_SOURCE_DIR}/tests/data/scenario_hashes.txt
                 $<TARGET_FILE:dualarm> ${DUALARM_PINNED_SCENARIOS})
set_tests_properties(determinism.PinnedScenarioHashes PROPERTIES LABELS "determinism;full" TIMEOUT 900)
