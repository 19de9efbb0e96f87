// camera board, camera calibrate: a camera calibrated once from photos of a
// printed ChArUco board, for `calibrate --camera`.

#include <iostream>
#include <memory>

#include "acquisition/virtual/sheet_renderer.h"
#include "calibration/camera_model.h"
#include "calibration/charuco_calibration.h"
#include "cli/commands.h"

namespace brushlab::cli {
namespace {

void AddBoardOptions(CLI::App* command, CharucoBoardOptions* board) {
  command->add_option("--squares-x", board->squares_x, "Squares across.")->capture_default_str();
  command->add_option("--squares-y", board->squares_y, "Squares down.")->capture_default_str();
  command->add_option("--square-mm", board->square_mm, "Side of a square as printed, mm.")
      ->capture_default_str();
  command->add_option("--marker-mm", board->marker_mm, "Side of a marker as printed, mm.")
      ->capture_default_str();
  command->add_option("--dictionary", board->dictionary, "The markers' OpenCV dictionary.")
      ->capture_default_str();
}

struct BoardArgs {
  CharucoBoardOptions board;
  std::string out;
};

struct CalibrateCameraArgs {
  std::vector<std::string> photos;
  std::string out;
  CameraCalibrationOptions options;
};

}  // namespace

void RegisterCameraCommands(CLI::App& app) {
  CLI::App* camera = app.add_subcommand(
      "camera", "A camera's lens calibrated once from photos of a ChArUco board.");
  camera->require_subcommand(1);

  auto board = std::make_shared<BoardArgs>();
  CLI::App* print = camera->add_subcommand(
      "board", "Write the ChArUco board as an image to print (at --px-per-mm, 100 % scale).");
  print->add_option("-o,--out", board->out, "The image to write (.png).")->required();
  AddBoardOptions(print, &board->board);
  print->add_option("--px-per-mm", board->board.px_per_mm, "Resolution of the image, px/mm.")
      ->capture_default_str();
  print->add_option("--margin-mm", board->board.margin_mm, "White margin around the board, mm.")
      ->capture_default_str();
  print->footer(
      "Print it unscaled on stiff flat card; measure a square: --square-mm must be its side.\n"
      "Examples:\n"
      "  brushlab camera board -o board.png\n"
      "  brushlab camera board -o small.png --squares-x 7 --squares-y 5 --square-mm 25 --marker-mm 18");
  print->callback([board] {
    WritePhoto(RenderCharucoBoard(board->board), board->out);
    std::cout << "wrote " << board->out << ": " << board->board.squares_x << " x "
              << board->board.squares_y << " squares of " << board->board.square_mm << " mm, "
              << board->board.dictionary << "\n";
  });

  auto args = std::make_shared<CalibrateCameraArgs>();
  CLI::App* calibrate = camera->add_subcommand(
      "calibrate",
      "Fit the camera's lens (OpenCV's model) to photos of the board and write it as YAML.");
  calibrate->add_option("PHOTOS", args->photos, "Photos of the board (PNG, JPEG, TIFF).")
      ->required();
  calibrate->add_option("-o,--out", args->out, "The camera file to write (.yaml).")->required();
  AddBoardOptions(calibrate, &args->options.board);
  calibrate->add_option("--min-corners", args->options.min_corners_per_photo,
                        "A photo with fewer board corners found is refused.")
      ->capture_default_str();
  calibrate->add_flag("--fit-k3", args->options.fit_k3,
                      "Fit the sixth-order radial term too (wide-angle lenses, many photos).");
  calibrate->add_option("--max-rms-px", args->options.max_rms_px,
                        "Largest acceptable reprojection RMS, px.")
      ->capture_default_str();
  calibrate->footer(
      "Photograph the board with the camera, lens, zoom, focus and resolution used for the "
      "sheets, 6-15 times, from different angles, filling the frame's corners too.\n"
      "Examples:\n"
      "  brushlab camera calibrate board-*.jpg -o camera.yaml\n"
      "  brushlab calibrate s.h5 --all photos/ --camera camera.yaml");
  calibrate->callback([args] {
    const CameraCalibrationSummary summary =
        CalibrateCameraFromPhotoFiles(args->photos, args->options);
    WriteCameraFile(summary.model, args->out);
    std::cout << summary.PhotoReport();
    std::cout << summary.BriefReport() << "\nwrote " << args->out << "\n";
  });
}

}  // namespace brushlab::cli
