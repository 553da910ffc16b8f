import react from "@vitejs/plugin-react";
import { defineConfig } from "vitest/config";

// In development the Flask server (jitterlab serve) answers the API; Vite serves the app.
const api = process.env.JITTERLAB_API ?? "http://127.0.0.1:5000";

export default defineConfig({
  base: "/",
  plugins: [react()],
  build: { outDir: "dist", emptyOutDir: true, sourcemap: false, chunkSizeWarningLimit: 1200 },
  server: {
    proxy: {
      "/api": api,
      "/admin/api": api,
      "/admin/login": api,
    },
  },
  test: {
    include: ["src/**/*.test.ts", "src/**/*.test.tsx"],
    environment: "node",
  },
});
