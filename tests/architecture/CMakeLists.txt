# Architecture test: the dependency arrows run one way. The link closure (its link libraries
# and, transitively, theirs) of each node executable and of the libraries that must stay free of
# DDS is written at configure time; the test checks that no node links the in-process
# experiment or any orchestrator library, that cdlab-plant links no controller or identifier
# code, that the run record, the report, the live run's decisions (cdlab_run_logic) and the
# dashboard's model link no DDS (and the model no HTTP), and the source rules of
# check_dependencies.sh.

function(cdlab_link_closure target out_var)
  set(seen "")
  set(queue "")
  get_target_property(direct ${target} LINK_LIBRARIES)
  if(direct)
    list(APPEND queue ${direct})
  endif()
  while(queue)
    list(POP_FRONT queue item)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" item "${item}")
    if(item MATCHES "^\\$<" OR NOT TARGET ${item} OR item IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${item})
    get_target_property(type ${item} TYPE)
    foreach(prop INTERFACE_LINK_LIBRARIES LINK_LIBRARIES)
      if(prop STREQUAL "LINK_LIBRARIES" AND type STREQUAL "INTERFACE_LIBRARY")
        continue()
      endif()
      get_target_property(more ${item} ${prop})
      if(more)
        list(APPEND queue ${more})
      endif()
    endforeach()
  endwhile()
  list(SORT seen)
  set(${out_var} "${seen}" PARENT_SCOPE)
endfunction()

set(closures "")
foreach(exe cdlab-plant cdlab-identifier cdlab-controller cdlab_record cdlab_report cdlab_run_logic
            cdlab_dashboard)
  if(TARGET ${exe})
    cdlab_link_closure(${exe} deps)
    string(APPEND closures "${exe}: ${deps}\n")
  endif()
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/link_closures.txt "${closures}")

add_test(NAME architecture_dependencies
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_dependencies.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/link_closures.txt)
set_tests_properties(architecture_dependencies PROPERTIES LABELS unit)
