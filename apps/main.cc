#include <iostream>

#include "cli.h"

int main(int argc, char** argv) { return psfm::cli::Main(argc, argv, std::cout, std::cerr); }
