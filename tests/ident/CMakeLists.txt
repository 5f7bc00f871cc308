softshape_add_test(ident_tuning_test SOURCES tuning_test.cpp
  LIBS softshape::ident LABELS unit)
softshape_add_test(ident_identification_test SOURCES identification_test.cpp
  LIBS softshape::ident LABELS unit)
