# The repository stands alone: no path outside it, no reference to a file it lacks
# (check_references.py; its --self-test runs the rules against a planted tree).
add_test(NAME Docs.ReferencesStayInsideTheRepository
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_references.py ${PROJECT_SOURCE_DIR})
add_test(NAME Docs.CheckerFindsPlantedReferences
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_references.py --self-test)
